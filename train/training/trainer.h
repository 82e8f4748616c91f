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

namespace rdpn::train {

struct FitOptions {
  bool resume = false;      // continue from train.out/checkpoint.pt
  int64_t stop_after = -1;  // stop (with a checkpoint) after this many steps of this run
  bool progress = true;     // progress bar / lines on stderr
};

struct FitResult {
  int64_t first_step = 0;            // 1-based step of the first update of this run
  int64_t last_step = 0;             // step of the last update
  std::vector<double> total_losses;  // per step of this run
  double samples_per_second = 0;
  double data_wait_share = 0;  // time in Loader::next() / wall time of the steps
  std::filesystem::path checkpoint;
};

FitResult fit(const TrainConfig& config, const FitOptions& options);

}  // namespace rdpn::train
