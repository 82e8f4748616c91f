#pragma once
// Batches for the training loop, made by loader threads ahead of time so that the network never
// waits. Deterministic for a seed: batch b holds the samples at positions b * B .. b * B + B - 1
// of the sample stream (epoch e = a permutation of the index drawn from (seed, e)), and sample g
// of the stream draws its Dynamic Zoom-In and augmentation from Rng(seed, g): the same batches
// whatever the number of threads, and a resumed run continues with the same batches.
#include <torch/torch.h>

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "train/model/net.h"
#include "train/training/dataset.h"
#include "train/training/losses.h"

namespace rdpn::train {

struct Batch {
  int64_t index = 0;
  NetInput input;
  LossTargets targets;
  torch::Tensor t_mm, k_org, box;  // [B, 3], [B, 3, 3], [B, 3] for decoding poses

  /// The batch on `device` (a copy unless it is already there).
  Batch to(const torch::Device& device) const;
};

struct LoaderOptions {
  int batch_size = 8;  // samples of one batch of this loader (of its shard)
  int threads = 2;     // 0: batches are made by the caller of next()
  int prefetch = 4;    // batches made ahead of the one asked for
  uint64_t seed = 1;
  bool train = true;  // Dynamic Zoom-In and augmentation; false: boxes as given, no jitter
  bool random_rotations = false;  // Dataset::random_pose_sample (the head phase's exact maps)
  // Data-parallel shards (distributed.h): the stream's batch b holds batch_size * shards samples,
  // and this loader's batch b is its part `shard`, positions shard * batch_size .. + batch_size.
  // One shard (the default) is the whole batch.
  int shard = 0;
  int shards = 1;
};

/// Stacks one tensor member of the samples: [B, ...].
torch::Tensor stack_samples(const std::vector<Sample>& samples, torch::Tensor Sample::*member);
/// The network inputs of the samples (anchors from the object table), on the CPU.
NetInput collate_inputs(const std::vector<Sample>& samples, const ObjectTable& objects);

/// Stacks samples into a batch (anchors from the object table).
Batch collate(const std::vector<Sample>& samples, const ObjectTable& objects, bool residual);

class Loader {
 public:
  Loader(const Dataset& dataset, const SampleOptions& sample_options, bool residual,
         const LoaderOptions& options, int64_t first_batch = 0);
  ~Loader();
  Loader(const Loader&) = delete;
  Loader& operator=(const Loader&) = delete;

  /// The next batch, in order; rethrows a loader thread's error.
  Batch next();
  /// Batch `index` made on the calling thread (what the threads make).
  Batch make(int64_t index) const;
  /// Seconds next() spent waiting for batches so far.
  double wait_seconds() const { return wait_seconds_; }

 private:
  size_t position(int64_t sample) const;  // index into the dataset of stream sample g
  void work();

  const Dataset& dataset_;
  SampleOptions sample_options_;
  bool residual_;
  LoaderOptions options_;
  int64_t next_;          // next batch next() returns
  int64_t next_to_make_;  // next batch a thread starts
  std::map<int64_t, Batch> ready_;
  std::exception_ptr error_;
  bool stop_ = false;
  mutable std::mutex mutex_;
  std::condition_variable ready_cv_, space_cv_;
  mutable std::mutex permutation_mutex_;
  mutable std::map<int64_t, std::vector<uint32_t>> permutations_;  // epoch -> order (recent)
  std::vector<std::thread> threads_;
  double wait_seconds_ = 0;
};

}  // namespace rdpn::train
