// The head phase: RDPN's pose predictor trained alone on exact geometric maps of random poses.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "render/util/error.h"
#include "tests/train/test_data.h"
#include "tests/train/training/resumed_fit.h"
#include "train/data/pose_encoding.h"
#include "train/metrics/pose_error.h"
#include "train/training/checkpoint.h"
#include "train/training/dataset.h"
#include "train/training/head_maps.h"
#include "train/training/loader.h"
#include "train/training/trainer.h"

namespace rdpn::train {
namespace {
namespace fs = std::filesystem;

// Median rotation error (deg) of the head on exact maps of `count` random poses drawn from
// stream `seed` (the training stream is another one: these poses are unseen).
double median_rotation_error(RdpnNet& net, const TrainConfig& c, const Dataset& dataset,
                             uint64_t seed, int count) {
  torch::NoGradGuard no_grad;
  net->eval();
  LoaderOptions o;
  o.batch_size = count;
  o.threads = 0;
  o.seed = seed;
  o.random_rotations = true;
  Loader loader(dataset, c.sample_options(), c.model.residual, o);
  const Batch batch = loader.next();
  HeadMapOptions exact;
  exact.enabled = false;
  const HeadMaps maps =
      make_head_maps(batch.targets, batch.input, neighbour_anchors(dataset.objects()),
                     c.model.residual, exact, seed, 0);
  NetOutput out;
  net->predict_pose(maps.maps, maps.input, &out);
  const auto r = rotation_from_6d(out.rot6d).to(torch::kDouble);
  const auto r_gt = batch.targets.rot_allo.to(torch::kDouble);
  std::vector<double> errors;
  for (int i = 0; i < count; ++i) {
    Eigen::Matrix3d a, b;
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 3; ++col) {
        a(row, col) = r[i][row][col].item<double>();
        b(row, col) = r_gt[i][row][col].item<double>();
      }
    errors.push_back(metrics::rotation_error_deg(a, b));
  }
  std::nth_element(errors.begin(), errors.begin() + count / 2, errors.end());
  return errors[count / 2];
}

// A batch of `count` random-pose samples of the tiny dataset, rendered as `options` says.
Batch random_pose_batch(const TrainConfig& c, const RandomPoseOptions& options, int count) {
  Dataset dataset(c.data, c.object_table_options());
  dataset.enable_random_poses(options);
  LoaderOptions o;
  o.batch_size = count;
  o.threads = 0;
  o.random_rotations = true;
  Loader loader(dataset, c.sample_options(), c.model.residual, o);
  return loader.next();
}

// Expects the pose head's inputs and targets of two batches (everything but rgb and xyz_fuse)
// to be the same tensors bit for bit.
void expect_same_head_tensors(const Batch& a, const Batch& b) {
  const std::vector<std::pair<const char*, std::pair<torch::Tensor, torch::Tensor>>> tensors = {
      {"xyz_out", {a.input.xyz_out, b.input.xyz_out}},
      {"uv", {a.input.uv, b.input.uv}},
      {"mask", {a.targets.mask, b.targets.mask}},
      {"region", {a.targets.region, b.targets.region}},
      {"coord", {a.targets.coord, b.targets.coord}},
      {"rot_allo", {a.targets.rot_allo, b.targets.rot_allo}},
      {"site", {a.targets.site, b.targets.site}},
      {"t_mm", {a.t_mm, b.t_mm}},
      {"box", {a.box, b.box}}};
  for (const auto& [name, pair] : tensors) {
    ASSERT_TRUE(pair.first.defined() && pair.second.defined()) << name;
    EXPECT_TRUE(torch::equal(pair.first, pair.second)) << name;
  }
}

TEST(HeadPhase, CorruptedMapsStayInRangeAndDeterministic) {
  TrainConfig c = test::tiny_config(test::fresh_dir());
  Dataset dataset(c.data, c.object_table_options());
  RandomPoseOptions exact_depth;
  exact_depth.depth_noise = DepthNoiseModel::none();
  const Batch batch = random_pose_batch(c, exact_depth, 4);
  const auto neighbours = neighbour_anchors(dataset.objects());
  ASSERT_EQ(neighbours.size(1), c.model.anchors);
  ASSERT_EQ(neighbours.size(2), 3);
  // No anchor is its own neighbour.
  const auto self = torch::arange(c.model.anchors).view({1, -1, 1});
  EXPECT_EQ((neighbours == self).sum().item<int64_t>(), 0);
  const HeadMaps a =
      make_head_maps(batch.targets, batch.input, neighbours, true, c.head.maps, 5, 3);
  const HeadMaps b =
      make_head_maps(batch.targets, batch.input, neighbours, true, c.head.maps, 5, 3);
  EXPECT_TRUE(torch::equal(a.maps.coordinates, b.maps.coordinates));
  EXPECT_TRUE(torch::equal(a.maps.region_prob, b.maps.region_prob));
  EXPECT_FALSE(torch::equal(a.maps.coordinates, batch.targets.coord));
  EXPECT_GE(a.maps.mask.min().item<float>(), 0.f);
  EXPECT_LE(a.maps.mask.max().item<float>(), 1.f);
  const auto sums = a.maps.region_prob.sum(1);
  EXPECT_LT((sums - 1).abs().max().item<float>(), 1e-4f);
  // With exact depth the random-pose samples are exact: every visible pixel has a region and
  // depth.
  const auto visible = batch.targets.mask.squeeze(1) > 0.5;
  ASSERT_GT(visible.sum().item<int64_t>(), 20);
  EXPECT_EQ((batch.targets.region.masked_select(visible) == 0).sum().item<int64_t>(), 0);
  EXPECT_EQ((batch.input.xyz_out.select(1, 2).masked_select(visible) <= 0).sum().item<int64_t>(),
            0);
}

// The random poses' frames keep the other instances as occluders and give the head a sensor's
// depth: the same draws (the target's pose is the same) with the other instances removed show
// more of the target, and the structured-light model leaves visible pixels without depth and
// moves the others, where the exact depth has every one.
TEST(HeadPhase, RandomPosesAreOccludedByTheFramesOtherInstancesAndReadASensorsDepth) {
  TrainConfig c = test::tiny_config(test::fresh_dir());
  c.data.max_instances = 0;
  RandomPoseOptions exact, alone, sensor;
  exact.depth_noise = alone.depth_noise = DepthNoiseModel::none();
  alone.occluders = false;
  const int count = 15;  // every instance of the tiny split once
  const Batch with_others = random_pose_batch(c, exact, count);
  const Batch without = random_pose_batch(c, alone, count);
  const Batch noisy = random_pose_batch(c, sensor, count);
  // The same draws give the same poses (unless a pose left the target hidden and was drawn
  // again): compare those samples.
  const auto same_pose = [&](const Batch& a, const Batch& b, int i) {
    return torch::equal(a.targets.rot_allo[i], b.targets.rot_allo[i]);
  };
  int compared = 0, occluded = 0, holes = 0, exact_holes = 0;
  for (int i = 0; i < count; ++i) {
    if (!same_pose(with_others, without, i) || !same_pose(with_others, noisy, i)) continue;
    ++compared;
    // Visible pixels in the image: the crop's mask pixels times the crop's pixel area.
    const auto image_pixels = [&](const Batch& b) {
      const double scale = b.box[i][2].item<double>() / b.targets.mask.size(3);
      return b.targets.mask[i].sum().item<double>() * scale * scale;
    };
    if (image_pixels(with_others) < 0.9 * image_pixels(without)) ++occluded;
    EXPECT_TRUE(torch::equal(noisy.targets.mask[i], with_others.targets.mask[i]));
    const auto visible = with_others.targets.mask[i][0] > 0.5;
    exact_holes += (with_others.input.xyz_out[i][2].masked_select(visible) <= 0).sum().item<int>();
    holes += (noisy.input.xyz_out[i][2].masked_select(visible) <= 0).sum().item<int>();
  }
  ASSERT_GE(compared, 10);
  // Measured on the tiny split: 3 of 15 (by 12 to 48 % of their pixels).
  EXPECT_GT(occluded, 0) << "no random pose of " << compared << " instances was occluded";
  EXPECT_EQ(exact_holes, 0) << "exact depth has holes";
  EXPECT_GT(holes, 0) << "the sensor's depth has no holes";
  EXPECT_FALSE(torch::equal(noisy.input.xyz_out, with_others.input.xyz_out));
}

// head.freeze: the end-to-end steps train everything but the head, which stays as the head
// phase left it; a resume across the phase boundary keeps that.
// The head phase traces only the window that each sample's crop and depth noise read: its samples
// are the whole frame's bit for bit, with occluders, the sensor model, Dynamic Zoom-In jitter and
// augmentation drawn as in training.
TEST(HeadPhase, CropWindowSamplesAreBitIdenticalToWholeFrameSamples) {
  TrainConfig c = test::tiny_config(test::fresh_dir());
  c.data.max_instances = 0;
  c.augment = AugmentOptions{};
  c.zoom = ZoomInOptions{};
  RandomPoseOptions window, whole;
  window.render = HeadRender::kCrop;
  whole.render = HeadRender::kFrame;
  const int count = 15;  // every instance of the tiny split once
  const Batch a = random_pose_batch(c, window, count);
  const Batch b = random_pose_batch(c, whole, count);
  expect_same_head_tensors(a, b);
  EXPECT_TRUE(torch::equal(a.input.rgb, b.input.rgb));
  EXPECT_TRUE(torch::equal(a.input.xyz_fuse, b.input.xyz_fuse));
  // Not vacuous: the targets are seen with depth, and some pixels lack it (the sensor model).
  const auto visible = a.targets.mask.squeeze(1) > 0.5;
  EXPECT_GT(visible.sum().item<int64_t>(), 15 * 20);
  EXPECT_GT((a.input.xyz_out.select(1, 2).masked_select(visible) > 0).sum().item<int64_t>(), 0);
}

// The head phase's default traces only the 4 x 4 blocks holding what the pose head's maps read
// (and what their depth noise reads): the head's inputs and targets are the crop window's bit for
// bit, occluders and the sensor model included; the backbone's inputs are left zero.
TEST(HeadPhase, SparseSamplesGiveTheHeadTheCropWindowsInputsBitForBit) {
  TrainConfig c = test::tiny_config(test::fresh_dir());
  c.data.max_instances = 0;
  c.augment.enabled = false;  // as the head phase samples
  c.zoom = ZoomInOptions{};
  RandomPoseOptions window, sparse;
  window.render = HeadRender::kCrop;
  ASSERT_EQ(sparse.render, HeadRender::kSparse) << "the default";
  const int count = 15;  // every instance of the tiny split once
  const Batch a = random_pose_batch(c, window, count);
  const Batch b = random_pose_batch(c, sparse, count);
  expect_same_head_tensors(a, b);
  EXPECT_EQ(b.input.rgb.abs().max().item<float>(), 0.f);
  EXPECT_EQ(b.input.xyz_fuse.abs().max().item<float>(), 0.f);
  EXPECT_GT(a.input.xyz_fuse.abs().max().item<float>(), 0.f);
  // Not vacuous: the targets are seen, some with the sensor's holes (missing depth at visible
  // pixels).
  const auto visible = a.targets.mask.squeeze(1) > 0.5;
  EXPECT_GT(visible.sum().item<int64_t>(), 15 * 20);
  const auto z = b.input.xyz_out.select(1, 2).masked_select(visible);
  EXPECT_GT((z > 0).sum().item<int64_t>(), 15 * 20);
  EXPECT_GT((z <= 0).sum().item<int64_t>(), 0);
  // Sparse samples refuse augmentation (their rgb is not made).
  c.augment.enabled = true;
  EXPECT_THROW(random_pose_batch(c, sparse, 2), rdpn::InternalError);
}

TEST(HeadPhase, FrozenHeadStaysAsTheHeadPhaseLeftIt) {
  TrainConfig c = test::tiny_config(test::fresh_dir());
  c.head.steps = 3;
  c.head.batch_size = 4;
  c.head.freeze = true;
  c.run.steps = 3;
  c.run.checkpoint_every = 100;
  FitOptions o;
  o.progress = false;
  o.stop_after = 3;
  fit(c, o);  // the head phase, then a checkpoint
  RdpnNet after_head(c.model), after_all(c.model);
  const fs::path checkpoint = fs::path(c.run.out) / "checkpoint.pt";
  ASSERT_EQ(load_checkpoint(checkpoint, after_head, nullptr).step, 3);
  o.resume = true;
  o.stop_after = -1;
  fit(c, o);
  ASSERT_EQ(load_checkpoint(checkpoint, after_all, nullptr).step, 6);
  const auto head_a = after_head->pose_head_parameters(),
             head_b = after_all->pose_head_parameters();
  ASSERT_EQ(head_a.size(), head_b.size());
  for (size_t i = 0; i < head_a.size(); ++i) EXPECT_TRUE(torch::equal(head_a[i], head_b[i])) << i;
  // The rest of the network did train.
  const auto all_a = after_head->parameters(), all_b = after_all->parameters();
  bool changed = false;
  for (size_t i = 0; i < all_a.size(); ++i) changed = changed || !torch::equal(all_a[i], all_b[i]);
  EXPECT_TRUE(changed);
}

// Stopped inside the head phase and resumed, a run logs the losses of an uninterrupted one, in
// the head phase and after it (Fit.ResumeEqualsAnUninterruptedRun stops in the end-to-end part).
TEST(HeadPhase, ResumeInsideTheHeadPhaseEqualsAnUninterruptedRun) {
  const fs::path root = test::fresh_dir();
  TrainConfig straight = test::tiny_config(root / "straight");
  straight.head.steps = 6;
  straight.head.batch_size = 4;
  straight.run.steps = 2;
  straight.run.checkpoint_every = 100;
  straight.optim = OptimizerOptions{};  // Ranger: lookahead state crosses the resume
  straight.optim.lr = 1e-3;
  const test::ResumedFit fits =
      test::fit_stopped_and_resumed(straight, (root / "split").string(), 3);
  ASSERT_EQ(fits.straight.total_losses.size(), 8u);
  test::expect_same_losses(fits);
}

// The head alone, trained for a short budget on exact maps of random rotations, reads the
// rotation off exact maps of rotations it has not seen.
// Measured on the tiny dataset of the built-in flying recipe: 12.7 deg after 1000 steps, 11.3
// after 1500, 9.0 after 2000 (untrained 138.7): issue 18's bar of 10 deg (2000 steps since the
// head phase's samples trace only what the head reads).
TEST(HeadPhase, RotationOfUnseenPosesFromExactMapsBelow10Degrees) {
  TrainConfig c = test::tiny_config(test::fresh_dir());
  c.data.obj_ids = {4};  // an object without symmetries (assets/symmetries.json)
  c.data.max_instances = 0;
  c.model.pose_channels = 64;
  c.model.pose_groups = 16;
  c.model.pose_fc = {256, 128};
  c.head.steps = 2000;
  c.head.batch_size = 32;
  c.head.lr = 3e-3;
  c.head.maps.enabled = false;
  c.head.occluders = false;  // the object alone, with exact depth: exact maps
  c.head.depth_noise = "none";
  c.run.steps = 0;
  c.run.threads = 2;
  c.run.log_every = 50;
  c.run.checkpoint_every = 1000;
  FitOptions quiet;
  quiet.progress = false;
  const FitResult result = fit(c, quiet);
  ASSERT_EQ(result.last_step, c.head.steps);
  RdpnNet net(c.model);
  load_checkpoint(result.checkpoint, net, nullptr);
  Dataset dataset(c.data, c.object_table_options());
  RandomPoseOptions exact;
  exact.occluders = false;
  exact.depth_noise = DepthNoiseModel::none();
  dataset.enable_random_poses(exact);
  RdpnNet untrained(c.model);
  const double before = median_rotation_error(untrained, c, dataset, 99, 64);
  const double after = median_rotation_error(net, c, dataset, 99, 64);
  std::printf(
      "head on exact maps of unseen poses: median rotation error %.1f deg (untrained %.1f)\n",
      after, before);
  EXPECT_GT(before, 60.0) << "an untrained head should be far off";
  EXPECT_LT(after, 10.0) << "median rotation error on unseen poses (deg), untrained " << before;
}

}  // namespace
}  // namespace rdpn::train
