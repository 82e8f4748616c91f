#include "train/estimate/network_estimator.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>

#include "render/util/error.h"
#include "train/data/pose_encoding.h"
#include "train/model/precision.h"
#include "train/model/torch_threads.h"
#include "train/training/checkpoint.h"
#include "train/training/head_maps.h"
#include "train/training/loader.h"

namespace rdpn::train {
namespace fs = std::filesystem;

fs::path training_models_folder(const TrainConfig& config) {
  if (!config.data.models.empty()) return config.data.models;
  if (config.data.splits.empty()) return {};
  fs::path split = fs::path(config.data.splits[0]).lexically_normal();
  if (split.filename().empty()) split = split.parent_path();
  return split.parent_path() / "models";
}

namespace {

torch::Device parse_device(const std::string& device) {
  if (device == "cpu") return torch::kCPU;
  if (device != "cuda") throw_input_error("", "--device", "cpu or cuda", device);
#ifndef RDPN_TRAIN_CUDA
  throw_input_error("", "--device", "cpu (this build has RDPN_TRAIN_CUDA off)", "cuda");
#else
  if (!torch::cuda::is_available())
    throw_input_error("", "--device", "cpu, or cuda with a CUDA LibTorch and a GPU", "cuda");
  return torch::kCUDA;
#endif
}

Eigen::Matrix3d matrix_of(const torch::Tensor& m) {
  const auto a = m.accessor<float, 2>();
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = a[i][j];
  return r;
}

}  // namespace

NetworkEstimator::NetworkEstimator(const NetworkEstimatorOptions& options) : options_(options) {
  const CheckpointInfo info = read_checkpoint_info(options.checkpoint);
  config_ = parse_config(info.config_yaml, options.checkpoint.string() + ": config");
  step_ = info.step;
  device_ = parse_device(options.device);
  precision_ = parse_precision(options.precision, "--precision");
  if (precision_ == Precision::kBf16 && !device_.is_cpu())
    throw_input_error("", "--precision", "fp32 with --device " + options.device,
                      "bf16 (CPU autocast)");
  set_torch_threads(options.threads, 1);

  const fs::path models = options.models.empty() ? training_models_folder(config_) : options.models;
  if (models.empty() || !fs::exists(models))
    throw_input_error(options.checkpoint.string(), "data.models",
                      "the models folder of the training run (or --models DIR)",
                      models.empty() ? "none" : models.string() + " (missing)");
  db_ = ObjectDb::load(models, config_.model.anchors);
  obj_ids_ = info.obj_ids.empty() ? config_.data.obj_ids : info.obj_ids;
  if (obj_ids_.empty())
    throw_input_error(options.checkpoint.string(), "obj_ids",
                      "the trained objects (checkpoints of this version store them)", "none");
  table_ = make_object_table(db_, obj_ids_, config_.object_table_options());
  if (table_.anchors_hash != info.anchors_hash || table_.models_hash != info.models_hash)
    throw_input_error(models.string(), "models / anchors",
                      "the models and anchors the checkpoint was trained with",
                      "different ones (hash mismatch)");

  sample_options_ = config_.sample_options();
  sample_options_.augment.enabled = false;

  if (options.dense_fit.icp) {
    for (int id : obj_ids_)
      model_points_.emplace(id, metrics::ModelPoints::from_mesh(db_.at(id).mesh));
  }

  net_ = RdpnNet(config_.model);
  load_checkpoint(options.checkpoint, net_, nullptr);
  net_->to(device_);
  net_->eval();
  if (options.head_on_exact_maps) {
    exact_renderer_ = std::make_unique<LabelRenderer>(db_);
    neighbours_ = neighbour_anchors(table_);
  }
}

NetworkEstimator::~NetworkEstimator() = default;

std::vector<PoseResult> NetworkEstimator::estimate(const RgbdImage& image,
                                                   const std::vector<PoseRequest>& requests) {
  using Clock = std::chrono::steady_clock;
  std::vector<PoseResult> results(requests.size());
  const int n = sample_options_.input_size;
  torch::NoGradGuard no_grad;
  for (size_t first = 0; first < requests.size(); first += options_.batch_size) {
    const auto start = Clock::now();
    const size_t last = std::min(requests.size(), first + options_.batch_size);
    std::vector<Sample> samples;
    for (size_t i = first; i < last; ++i) {
      const PoseRequest& request = requests[i];
      const int row = table_.row(request.obj_id);
      samples.push_back(make_test_sample(image.bgr, image.depth_mm, image.k,
                                         request.bbox_xywh.data(), row, sample_options_));
    }
    const NetInput cpu_input = collate_inputs(samples, table_);
    const NetInput input = input_to(cpu_input, device_);
    NetOutput out = forward_in(net_, input, precision_);
    if (options_.head_on_exact_maps) {
      const NetOutput exact = head_on_exact_maps(image, requests, first, last);
      out.rot6d = exact.rot6d;
      out.site = exact.site;
    }
    const torch::Tensor rot_allo = rotation_from_6d(out.rot6d).to(torch::kCPU);
    const torch::Tensor t =
        site_decode(out.site, stack_samples(samples, &Sample::k_org).to(device_),
                    stack_samples(samples, &Sample::box).to(device_), n)
            .to(torch::kCPU);
    const auto t_acc = t.accessor<float, 2>();
    for (size_t i = first; i < last; ++i) {
      const int b = static_cast<int>(i - first);
      PoseResult& r = results[i];
      r.obj_id = requests[i].obj_id;
      r.score = requests[i].score;
      r.cam_from_obj.t_mm = Eigen::Vector3d(t_acc[b][0], t_acc[b][1], t_acc[b][2]);
      r.cam_from_obj.R = egocentric_from_allocentric(matrix_of(rot_allo[b]), r.cam_from_obj.t_mm);
    }
    if (uses_depth_fit()) fit_batch_to_depth(image, requests, first, last, out, results);
    const double seconds =
        std::chrono::duration<double>(Clock::now() - start).count() / (last - first);
    for (size_t i = first; i < last; ++i) results[i].time_s = seconds;
  }
  return results;
}

NetOutput NetworkEstimator::head_on_exact_maps(const RgbdImage& image,
                                               const std::vector<PoseRequest>& requests,
                                               size_t first, size_t last) {
  const std::vector<GtInstance>* gt = requests[first].image_gt;
  for (size_t i = first; i < last; ++i) {
    if (!requests[i].image_gt || requests[i].image_gt != gt || requests[i].gt_index < 0 ||
        requests[i].gt_index >= static_cast<int>(gt->size()))
      throw_input_error("", "--head-maps exact", "ground-truth boxes (the requests' ground truth)",
                        "requests without it");
  }
  Frame frame;
  frame.bgr = image.bgr;
  frame.depth_mm = image.depth_mm;
  frame.k = image.k;
  frame.gt = *gt;
  LabelPassOptions pass;
  pass.amodal = false;
  set_frame_labels(exact_renderer_->render(image.k, frame.gt, pass).labels, &frame);
  std::vector<Sample> samples;
  for (size_t i = first; i < last; ++i) {
    const int row = table_.row(requests[i].obj_id);
    samples.push_back(make_sample(frame, requests[i].gt_index, requests[i].bbox_xywh.data(),
                                  table_.entries[row], row, sample_options_, nullptr));
  }
  Batch batch = collate(samples, table_, config_.model.residual).to(device_);
  HeadMapOptions exact;
  exact.enabled = false;
  const HeadMaps maps =
      make_head_maps(batch.targets, batch.input, neighbours_, config_.model.residual, exact, 0, 0);
  NetOutput out;
  predict_pose_in(net_, maps.maps, maps.input, &out, precision_);
  return out;
}

bool NetworkEstimator::uses_depth_fit() const {
  return options_.dense_fit.source != PoseSource::kHead || options_.dense_fit.icp;
}

void NetworkEstimator::fit_batch_to_depth(const RgbdImage& image,
                                          const std::vector<PoseRequest>& requests, size_t first,
                                          size_t last, const NetOutput& out,
                                          std::vector<PoseResult>& results) const {
  // The tensors are read here, one crop after the other; the fits, plain C++, run in parallel
  // (each writes its own result: the same poses whatever the thread count).
  std::vector<CropPrediction> predictions;
  for (size_t i = first; i < last; ++i)
    predictions.push_back(
        decode_crop(out, static_cast<int64_t>(i - first), table_, table_.row(requests[i].obj_id)));
  tbb::task_arena arena(std::max(1, options_.threads));
  arena.execute([&] {
    tbb::parallel_for(first, last, [&](size_t i) {
      results[i].cam_from_obj =
          fit_to_depth(image, requests[i], predictions[i - first], results[i].cam_from_obj);
    });
  });
}

Pose NetworkEstimator::fit_to_depth(const RgbdImage& image, const PoseRequest& request,
                                    const CropPrediction& prediction, const Pose& head) const {
  const int m = config_.model.output_size();
  const CropBox box = crop_box_from_bbox(request.bbox_xywh.data(), image.k.width, image.k.height,
                                         sample_options_.zoom, nullptr);
  const DenseFitOptions& fit = options_.dense_fit;
  const ObjectModel& object = db_.at(request.obj_id);
  FitModel model;
  const auto points = model_points_.find(request.obj_id);
  if (points != model_points_.end()) model.points = &points->second;
  model.rgb = &object.mesh.colors;
  model.diameter_mm = object.info.diameter_mm;
  // Only the maps the chosen steps read (dense_pose_fit.h).
  CropObservation observation;
  if (fit.source != PoseSource::kHead)
    observation.cam_xyz_m = crop_camera_xyz(image.depth_mm, image.k, box, m);
  if (fit.icp) observation.cam_xyz_2m = crop_camera_xyz(image.depth_mm, image.k, box, 2 * m);
  if (fit.icp && fit.colour_tolerance > 0 && model.has_colours() && !image.bgr.empty() &&
      image.bgr.type() == CV_8UC3)
    observation.bgr_2m = warp_nearest(image.bgr, crop_affine(box, 2 * m), 2 * m);
  return dense_pose(head, prediction, observation, model, fit);
}

}  // namespace rdpn::train
