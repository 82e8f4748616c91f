#pragma once
// The training loop of `rdpn-train fit`: data (dataset.h, loader.h), network (net.h), losses,
// optimiser and schedule, with, in the run folder train.out:
//   config.yaml     the resolved configuration
//   checkpoint.pt   written atomically every train.checkpoint_every steps and at the end
//   log.csv         step, lr, every loss term, samples/s, share of step time waiting for data
//   losses.png      the loss curves (rewritten with every checkpoint)
// A NaN or Inf loss stops the run with an rdpn::Error; the last checkpoint stays as it was.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "train/training/config.h"
#include "train/training/distributed.h"

namespace rdpn::train {

struct FitOptions {
  bool resume = false;      // continue from train.out/checkpoint.pt
  int64_t stop_after = -1;  // stop (with a checkpoint) after this many steps of this run
  bool progress = true;     // progress bar / lines on stderr (rank 0 only)
  // Data-parallel world (distributed.h; one process by default). train.batch_size and
  // head.batch_size stay the global batches: each rank takes batch / world_size samples of every
  // batch (its shard), gradients and logged losses are averaged over the ranks every step, and
  // rank 0 alone writes config.yaml, log.csv, losses.png and checkpoints. Every rank starts from
  // rank 0's parameters and buffers; BatchNorm normalises with each rank's own batch statistics
  // and its running statistics are rank 0's, broadcast every step (as DDP's broadcast_buffers).
  WorldOptions world;
};

struct FitResult {
  int64_t first_step = 0;            // 1-based step of the first update of this run
  int64_t last_step = 0;             // step of the last update
  std::vector<double> total_losses;  // per step of this run
  double samples_per_second = 0;     // all ranks together
  double data_wait_share = 0;        // time in Loader::next() / wall time of the steps
  double collective_share = 0;       // time in the data-parallel collectives / wall time (rank 0)
  std::filesystem::path checkpoint;
};

FitResult fit(const TrainConfig& config, const FitOptions& options);

}  // namespace rdpn::train
