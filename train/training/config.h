#pragma once
// The training configuration: one YAML file (train/configs/*.yaml), every key optional with the
// defaults below, unknown keys and wrong types are errors naming the file and the key. The
// resolved configuration (every key, defaults filled in) is saved with each run. Keys are listed
// in train/README.md.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "train/data/augment.h"
#include "train/data/crop.h"
#include "train/data/object_table.h"
#include "train/data/sample.h"
#include "train/model/net_options.h"
#include "train/training/head_maps.h"
#include "train/training/losses.h"
#include "train/training/optimizer.h"

namespace rdpn::train {

struct DataConfig {
  std::vector<std::string> splits;  // BOP split folders DATASET/SPLIT (relative to the cwd)
  std::string models;               // BOP models folder; default: DATASET/models of splits[0]
  double visib_fract_min = 0.1;     // instances with visib_fract above this
  std::vector<int> obj_ids;         // empty = every object of the splits
  std::string labels = "auto";      // auto (files where present, else rendered), files, render
  int cache_frames = 32;            // decoded frames kept in memory (about 7 MB each at VGA)
  int max_instances = 0;            // > 0: only the first N instances of the index (debugging)
};

struct RunConfig {
  int64_t steps = 1000;
  int batch_size = 8;
  // Gradient accumulation: each process's share of a batch goes through the network in this
  // many micro-batches (forward and backward each; BatchNorm normalises each with its own
  // statistics), their gradients averaged before the update. The same updates as this many
  // data-parallel processes (training/distributed.h).
  int micro_batches = 1;
  uint64_t seed = 1;
  int threads = 2;          // torch::set_num_threads
  int interop_threads = 1;  // at::set_num_interop_threads
  int loader_threads = 2;   // sample-making threads
  int prefetch = 4;         // batches made ahead
  int64_t checkpoint_every = 200;
  int64_t keep_every = 0;  // also keep checkpoint-STEP.pt at multiples of this (0: none)
  int64_t log_every = 10;
  std::string out = "runs/rdpn";
  std::string device = "cpu";  // cpu or cuda (a CUDA build of LibTorch)
  // The network's forward passes: fp32, or bf16 by CPU autocast (model/precision.h; cpu only).
  std::string precision = "fp32";
};

/// The head phase: before the end-to-end steps, the pose predictor alone trains on the batch's
/// exact geometric maps with corruption (head_maps.h); rot, centroid and z losses only.
struct HeadPhaseConfig {
  int64_t steps = 0;    // head-phase updates before train.steps end-to-end ones (0: none)
  int batch_size = 32;  // samples per head-phase update
  double lr = 1e-3;     // the optim section's optimiser on the head's parameters alone
  int64_t warmup_steps = 50;
  bool random_rotations = true;  // poses: random (Dataset::random_pose_sample) or dataset
  bool occluders = true;         // random poses among the frame's other instances (or alone)
  std::string depth_noise = "structured_light";  // random poses' depth: a sensor model or none
  // What random poses trace (HeadRender): "sparse" (the pixels the pose head's maps read),
  // "crop" (the window the sample's crop reads) or "frame" (the whole image); the same head
  // inputs bit for bit, at a fraction of the cost.
  std::string render = "sparse";
  bool freeze = false;  // the end-to-end steps leave the head as this phase left it
  // Weight of a second pose loss in every end-to-end step: the head on the batch's own exact maps,
  // corrupted as in this phase (`maps`), beside the head on the decoder's maps; 0: none. Keeps
  // the head reading geometry while the decoder's maps are still poor.
  double exact_weight = 0;
  HeadMapOptions maps;
};

struct TrainConfig {
  DataConfig data;
  AugmentOptions augment;
  ZoomInOptions zoom;
  std::string preset = "cpu";
  NetOptions model = NetOptions::preset("cpu");
  ResidualNorm residual_norm = ResidualNorm::kExtent;
  double xyz_scale_mm = 1000.0;
  bool xyz_zoom = false;  // model.xyz_input: zoom (official: divided by n / side) or absolute
  bool recompute_anchors = false;  // model.recompute_anchors: K other than anchors.json's
  LossWeights loss;
  int pm_points = 3000;
  int continuous_steps = 36;
  OptimizerOptions optim;
  ScheduleOptions schedule;
  HeadPhaseConfig head;
  RunConfig run;

  ObjectTableOptions object_table_options() const;
  /// How samples are made for this configuration (training adds no more than `zoom`, `augment`).
  SampleOptions sample_options() const;
};

/// Reads `file`, applies `overrides` ("section.key=value", value in YAML syntax) and validates.
TrainConfig load_config(const std::filesystem::path& file,
                        const std::vector<std::string>& overrides = {});
/// Parses YAML text (`where` names it in errors).
TrainConfig parse_config(const std::string& yaml_text, const std::string& where,
                         const std::vector<std::string>& overrides = {});
/// The resolved configuration as YAML: every key; parse_config of it gives the same config.
std::string config_to_yaml(const TrainConfig& config);

}  // namespace rdpn::train
