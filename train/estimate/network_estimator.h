#pragma once
// The RDPN network of a checkpoint as a PoseEstimator: crops every request's box (the test-time
// crop of sample.h: the box as given, no jitter), runs the network in batches, and decodes the
// allocentric 6D rotation and SITE translation (pose_encoding.h) into cam_from_obj; optionally
// replaces or refines that pose with the depth (dense_pose_fit.h).
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "render/models/object_db.h"
#include "render/raycast/label_renderer.h"
#include "train/data/object_table.h"
#include "train/data/sample.h"
#include "train/estimate/dense_pose_fit.h"
#include "train/estimate/pose_estimator.h"
#include "train/model/net.h"
#include "train/model/precision.h"
#include "train/training/config.h"

namespace rdpn::train {

struct NetworkEstimatorOptions {
  std::filesystem::path checkpoint;  // checkpoint.pt of `rdpn-train fit`
  std::filesystem::path models;      // BOP models folder; empty: the training configuration's
  int threads = 2;                   // torch::set_num_threads
  int batch_size = 8;                // crops per forward pass
  std::string device = "cpu";        // cpu, or cuda in a CUDA build
  std::string precision = "fp32";    // of the forward pass: fp32, or bf16 (cpu; precision.h)
  DenseFitOptions dense_fit;         // pose head (default), or a 3D-3D fit and / or ICP
  // A diagnostic: the head reads the exact maps of the requests' ground truth (mask, regions,
  // residuals rendered at the true poses of the image's instances, occlusion included; the
  // crop's own Cxyz64 and UV) instead of the decoder's, so that eval separates the head's error
  // from the decoder's. Needs PoseRequest::image_gt (ground-truth boxes in eval).
  bool head_on_exact_maps = false;
};

class NetworkEstimator : public PoseEstimator {
 public:
  /// Loads the checkpoint, its configuration and the object models; throws rdpn::Error naming
  /// the file when the checkpoint is unusable or the models differ from the training ones.
  explicit NetworkEstimator(const NetworkEstimatorOptions& options);
  ~NetworkEstimator() override;

  std::vector<PoseResult> estimate(const RgbdImage& image,
                                   const std::vector<PoseRequest>& requests) override;
  const std::vector<int>& obj_ids() const override { return obj_ids_; }
  std::string name() const override { return "rdpn"; }

  const TrainConfig& config() const { return config_; }
  const ObjectDb& db() const { return db_; }
  int64_t step() const { return step_; }

 private:
  bool uses_depth_fit() const;
  /// results[first, last) (requests[first, last), the batch `out`) by options_.dense_fit, from
  /// the head's poses they hold; the crops in parallel (options_.threads).
  void fit_batch_to_depth(const RgbdImage& image, const std::vector<PoseRequest>& requests,
                          size_t first, size_t last, const NetOutput& out,
                          std::vector<PoseResult>& results) const;
  /// The head's output for requests[first, last) read from the exact maps of their ground truth
  /// (NetworkEstimatorOptions::head_on_exact_maps).
  NetOutput head_on_exact_maps(const RgbdImage& image, const std::vector<PoseRequest>& requests,
                               size_t first, size_t last);
  /// The pose of one request from its decoded crop, by options_.dense_fit, from `head`.
  Pose fit_to_depth(const RgbdImage& image, const PoseRequest& request,
                    const CropPrediction& prediction, const Pose& head) const;

  NetworkEstimatorOptions options_;
  TrainConfig config_;
  ObjectDb db_;
  ObjectTable table_;
  std::vector<int> obj_ids_;
  SampleOptions sample_options_;
  std::map<int, metrics::ModelPoints> model_points_;  // for ICP, by obj_id
  RdpnNet net_{nullptr};
  std::unique_ptr<LabelRenderer> exact_renderer_;  // head_on_exact_maps only
  torch::Tensor neighbours_;                       // of the anchors (head_maps.h)
  torch::Device device_{torch::kCPU};
  Precision precision_ = Precision::kFp32;
  int64_t step_ = 0;
};

/// The models folder a training configuration used (data.models, else DATASET/models of the
/// first split), as written in the configuration (relative to the working directory).
std::filesystem::path training_models_folder(const TrainConfig& config);

}  // namespace rdpn::train
