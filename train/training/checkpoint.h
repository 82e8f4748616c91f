#pragma once
// Checkpoints: one LibTorch archive holding the model (parameters and BatchNorm buffers), the
// optimiser's whole state, the step, the resolved configuration (YAML) and the hashes of the
// anchors and models it was trained with, and checksums of the model's and the optimiser's
// tensors (verified on load: a corrupt tensor is an error). Serialised in memory, then written
// atomically (temporary file, then rename), so an interrupted or failed write (a full disk)
// leaves the previous checkpoint intact and no partial file.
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
  int world_size = 1;        // processes of the data-parallel run that wrote it (distributed.h)
};

void save_checkpoint(const std::filesystem::path& file, RdpnNet& net, const Optimizer& optimizer,
                     const CheckpointInfo& info);
/// Loads into `net` (and `optimizer` when given); throws rdpn::Error naming the file when it is
/// missing, unreadable, does not fit the network or its tensors do not match their checksums.
CheckpointInfo load_checkpoint(const std::filesystem::path& file, RdpnNet& net,
                               Optimizer* optimizer);
/// Only the metadata (step, config, hashes).
CheckpointInfo read_checkpoint_info(const std::filesystem::path& file);
/// Removes the temporary checkpoint files (".tmp-PID-checkpoint.pt") a killed run left in `dir`.
void remove_stale_checkpoint_temporaries(const std::filesystem::path& dir);

}  // namespace rdpn::train
