#pragma once
// Checkpoints: one LibTorch archive holding the model (parameters and BatchNorm buffers), the
// optimiser's whole state, the step, the resolved configuration (YAML) and the hashes of the
// anchors and models it was trained with. Written atomically (temporary file, then rename), so
// an interrupted write leaves the previous checkpoint intact.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "train/model/net.h"
#include "train/training/optimizer.h"

namespace rdpn::train {

struct CheckpointInfo {
  int64_t step = 0;
  std::string config_yaml;
  uint64_t anchors_hash = 0, models_hash = 0;
  std::vector<int> obj_ids;  // the object table's rows, in order (empty in older checkpoints)
};

void save_checkpoint(const std::filesystem::path& file, RdpnNet& net, const Optimizer& optimizer,
                     const CheckpointInfo& info);
/// Loads into `net` (and `optimizer` when given); throws rdpn::Error naming the file when it is
/// missing, unreadable or does not fit the network.
CheckpointInfo load_checkpoint(const std::filesystem::path& file, RdpnNet& net,
                               Optimizer* optimizer);
/// Only the metadata (step, config, hashes).
CheckpointInfo read_checkpoint_info(const std::filesystem::path& file);

}  // namespace rdpn::train
