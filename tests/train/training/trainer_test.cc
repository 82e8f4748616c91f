// Data, training loop and checkpoints end to end on a tiny rendered split: the samples agree with
// their labels and with their depth at the GT pose, file and rendered labels give the same targets,
// the loader is deterministic, a tiny overfit run lowers the loss by 90 %, and resume equals an
// uninterrupted run.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>

#include "render/util/error.h"
#include "render/util/random.h"
#include "tests/render/test_shell.h"
#include "tests/train/test_data.h"
#include "tests/train/training/resumed_fit.h"
#include "train/training/checkpoint.h"
#include "train/training/config.h"
#include "train/training/dataset.h"
#include "train/training/loader.h"
#include "train/training/trainer.h"

namespace rdpn::train {
namespace {
namespace fs = std::filesystem;

TEST(Dataset, SamplesAgreeWithTheirLabels) {
  TrainConfig c = test::tiny_config(test::fresh_dir());
  c.data.max_instances = 0;
  const Dataset dataset(c.data, c.object_table_options());
  ASSERT_GE(dataset.size(), 4u);
  const ObjectTable& objects = dataset.objects();
  const SampleOptions options = c.sample_options();
  for (size_t i = 0; i < dataset.size(); ++i) {
    const Sample s = dataset.sample(i, options, nullptr);
    const int64_t m = c.model.output_size();
    ASSERT_EQ(s.mask.sizes(), (std::vector<int64_t>{1, m, m}));
    ASSERT_EQ(s.rgb.sizes(), (std::vector<int64_t>{3, 64, 64}));
    EXPECT_GT(s.mask.sum().item<double>(), 0) << "instance " << i;
    // anchor[region - 1] + residual = coordinate at every visible pixel (same normalisation).
    const auto visible = s.mask[0] > 0.5;
    const auto anchors = objects.anchors_norm[s.obj_row];  // [K, 3]
    const auto region = s.region.masked_select(visible) - 1;
    EXPECT_GE(region.min().item<int64_t>(), 0);
    for (int c3 = 0; c3 < 3; ++c3) {
      const auto sum =
          anchors.select(1, c3).index_select(0, region) + s.residual[c3].masked_select(visible);
      EXPECT_LT((sum - s.coord[c3].masked_select(visible)).abs().max().item<double>(), 1e-5);
    }
    // The camera xyz at visible pixels lies about the object's translation (within a diameter).
    const double zoom = c.xyz_zoom ? c.model.input_size / s.box[2].item<double>() : 1.0;
    const double z = (s.xyz_out[2].masked_select(visible)).mean().item<double>() * 1000.0 * zoom;
    EXPECT_NEAR(z, s.t_mm[2].item<double>(), 200.0);
  }
  // With an Rng the sample is deterministic for the same seed and stream.
  Rng r1(5, 9), r2(5, 9);
  TrainConfig aug = c;
  aug.augment.enabled = true;
  const SampleOptions augmented = aug.sample_options();
  EXPECT_TRUE(
      torch::equal(dataset.sample(1, augmented, &r1).rgb, dataset.sample(1, augmented, &r2).rgb));
}

// The label crop and the depth crop are the same pixels: the target object coordinates moved by
// the ground-truth pose land on the camera xyz map back-projected from the depth crop (mm).
TEST(Dataset, AKOtherThanTheModelsFoldersAnchorsJsonIsAnErrorUnlessRecomputed) {
  TrainConfig c = test::tiny_config(test::fresh_dir());
  c.model.anchors = 16;  // the tiny dataset's anchors.json has K = 8
  try {
    const Dataset dataset(c.data, c.object_table_options());
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("model.anchors"), std::string::npos) << message;
    EXPECT_NE(message.find("anchors.json, 8"), std::string::npos) << message;
    EXPECT_NE(message.find("found 16"), std::string::npos) << message;
  }
  c.recompute_anchors = true;  // the K ablation asks for it explicitly
  const Dataset dataset(c.data, c.object_table_options());
  EXPECT_EQ(dataset.objects().anchors_norm.size(1), 16);
}

TEST(Dataset, AMissingSplitAndAnUnknownObjectAreNamedAsSuch) {
  const auto message = [](const TrainConfig& c) {
    try {
      const Dataset dataset(c.data, c.object_table_options());
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  TrainConfig c = test::tiny_config(test::fresh_dir());
  c.data.splits.push_back("/no/such/dataset/train_pbr");
  const std::string split = message(c);
  EXPECT_NE(split.find("data.splits"), std::string::npos) << split;
  EXPECT_NE(split.find("/no/such/dataset/train_pbr"), std::string::npos) << split;
  c = test::tiny_config(test::fresh_dir());
  c.data.obj_ids = {42};
  const std::string object = message(c);
  EXPECT_NE(object.find("data.obj_ids: expected ids of objects"), std::string::npos) << object;
  EXPECT_NE(object.find("found 42"), std::string::npos) << object;
}

TEST(Config, RepeatedKeysAndTyposNameTheLine) {
  const auto message = [](const std::string& yaml, const std::vector<std::string>& sets = {}) {
    try {
      parse_config(yaml, "my.yaml", sets);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string repeated = message("train:\n  steps: 3\n  steps: 4\n");
  EXPECT_NE(repeated.find("my.yaml: train.steps (line 3)"), std::string::npos) << repeated;
  EXPECT_NE(repeated.find("first on line 2"), std::string::npos) << repeated;
  const std::string typo = message("optim:\n  lr: 0.001\n  warmup_step: 5\n");
  EXPECT_NE(typo.find("optim.warmup_step (line 3)"), std::string::npos) << typo;
  EXPECT_NE(typo.find("did you mean 'warmup_steps'"), std::string::npos) << typo;
  const std::string overridden = message("", {"train.threads=0"});  // a --set has no line
  EXPECT_NE(overridden.find("train.threads: expected an integer in [1, 4096]"), std::string::npos)
      << overridden;
  EXPECT_EQ(overridden.find("(line"), std::string::npos) << overridden;
  const std::string range = message("train: {threads: 0}");
  EXPECT_NE(range.find("train.threads (line 1): expected an integer in [1, 4096], found '0'"),
            std::string::npos)
      << range;
}

TEST(Dataset, TargetCoordinatesAtTheGtPoseMeetTheCameraXyzMap) {
  TrainConfig c = test::tiny_config(test::fresh_dir());
  c.data.max_instances = 0;
  const Dataset dataset(c.data, c.object_table_options());
  const SampleOptions options = c.sample_options();
  for (size_t i = 0; i < dataset.size(); ++i) {
    const Sample s = dataset.sample(i, options, nullptr);
    const InstanceRef& ref = dataset.instance(i);
    const Pose pose = dataset.frame(ref)->gt.at(ref.gt_index).cam_from_obj;
    const ObjectEntry& object = dataset.objects().entries.at(s.obj_row);
    const auto coord = s.coord.accessor<float, 3>(), xyz = s.xyz_out.accessor<float, 3>();
    const auto mask = s.mask.accessor<float, 3>();
    // Camera xyz in mm: the input unit times the zoom ratio n / side (xyz_input: zoom).
    const double side = s.box[2].item<double>();
    const double to_mm = c.xyz_scale_mm * (c.xyz_zoom ? c.model.input_size / side : 1.0);
    std::vector<double> errors;
    for (int64_t y = 0; y < coord.size(1); ++y)
      for (int64_t x = 0; x < coord.size(2); ++x) {
        if (mask[0][y][x] < 0.5 || xyz[2][y][x] <= 0) continue;
        Eigen::Vector3d obj;
        for (int a = 0; a < 3; ++a)
          obj[a] = coord[a][y][x] * object.scale_mm[a] + object.centre_mm[a];
        const Eigen::Vector3d cam(xyz[0][y][x], xyz[1][y][x], xyz[2][y][x]);
        errors.push_back((pose.apply(obj) - cam * to_mm).norm());
      }
    ASSERT_GT(errors.size(), 10u) << "instance " << i;
    std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
    EXPECT_LT(errors[errors.size() / 2], 2.0) << "instance " << i << ": median error (mm)";
  }
}

TEST(Dataset, RenderedLabelsGiveTheSameTargetsAsLabelFiles) {
  TrainConfig c = test::tiny_config(test::fresh_dir());
  const Dataset files(c.data, c.object_table_options());
  c.data.labels = "render";
  const Dataset rendered(c.data, c.object_table_options());
  ASSERT_TRUE(rendered.renders_labels(rendered.instance(0)));
  ASSERT_FALSE(files.renders_labels(files.instance(0)));
  const SampleOptions options = c.sample_options();
  for (size_t i = 0; i < files.size(); ++i) {
    const Sample a = files.sample(i, options, nullptr), b = rendered.sample(i, options, nullptr);
    EXPECT_TRUE(torch::equal(a.mask, b.mask));
    EXPECT_TRUE(torch::equal(a.region, b.region));
    EXPECT_TRUE(torch::equal(a.residual, b.residual));
  }
}

TEST(Loader, SameBatchesWhateverTheThreadCount) {
  TrainConfig c = test::tiny_config(test::fresh_dir());
  c.augment.enabled = true;
  c.zoom = ZoomInOptions{};
  const Dataset dataset(c.data, c.object_table_options());
  LoaderOptions o;
  o.batch_size = 3;  // batches straddle epochs of 4 samples
  o.threads = 0;
  Loader inline_loader(dataset, c.sample_options(), true, o);
  o.threads = 2;
  Loader threaded(dataset, c.sample_options(), true, o, 0);
  for (int b = 0; b < 4; ++b) {
    const Batch x = inline_loader.next(), y = threaded.next();
    EXPECT_EQ(x.index, b);
    EXPECT_TRUE(torch::equal(x.input.rgb, y.input.rgb)) << "batch " << b;
    EXPECT_TRUE(torch::equal(x.targets.site, y.targets.site)) << "batch " << b;
  }
  // A loader started at batch 2 (a resumed run) gives batch 2 first.
  Loader resumed(dataset, c.sample_options(), true, o, 2);
  EXPECT_TRUE(torch::equal(resumed.next().input.rgb, inline_loader.make(2).input.rgb));
}

TEST(Fit, TinyOverfitLowersTheLossBy90Percent) {
  TrainConfig c = test::tiny_config(test::fresh_dir());
  c.run.steps = 200;
  c.optim.lr = 0.004;
  c.run.checkpoint_every = 1000;
  c.run.log_every = 10;
  FitOptions options;
  options.progress = false;
  const FitResult result = fit(c, options);
  ASSERT_EQ(result.total_losses.size(), 200u);
  const double first = result.total_losses.front(), last = result.total_losses.back();
  std::printf("overfit: total loss %.4f -> %.4f (%.1f %%)\n", first, last, 100 * last / first);
  EXPECT_LT(last, 0.1 * first);
  EXPECT_TRUE(fs::exists(fs::path(c.run.out) / "checkpoint.pt"));
  EXPECT_TRUE(fs::exists(fs::path(c.run.out) / "log.csv"));
  EXPECT_TRUE(fs::exists(fs::path(c.run.out) / "losses.png"));
  EXPECT_TRUE(fs::exists(fs::path(c.run.out) / "config.yaml"));
  // The checkpoint reloads into a network with identical outputs.
  torch::manual_seed(123);
  RdpnNet net(c.model);
  const CheckpointInfo info = load_checkpoint(fs::path(c.run.out) / "checkpoint.pt", net, nullptr);
  EXPECT_EQ(info.step, 200);
  EXPECT_EQ(info.config_yaml, config_to_yaml(c));
}

TEST(Fit, ResumeEqualsAnUninterruptedRun) {
  const fs::path root = test::fresh_dir();
  TrainConfig straight = test::tiny_config(root / "straight");
  straight.run.steps = 8;
  straight.run.checkpoint_every = 3;
  straight.optim = OptimizerOptions{};  // Ranger: lookahead state (k = 6) crosses the resume
  straight.optim.lr = 1e-3;
  straight.schedule.warmup_steps = 2;
  straight.schedule.anneal_point = 0.5;
  test::CopyChanges changes;
  // Kept checkpoints and loader threads change nothing of the run.
  changes.copy = [](TrainConfig& split) { split.run.keep_every = 4; };
  changes.before_resume = [](TrainConfig& split) { split.run.loader_threads = 2; };
  // The stopped copy checkpoints at 3 (interval) and at 4 (stop).
  const test::ResumedFit fits =
      test::fit_stopped_and_resumed(straight, (root / "split").string(), 4, changes);
  ASSERT_EQ(fits.straight.total_losses.size(), 8u);
  ASSERT_EQ(fits.resumed.total_losses.size(), 4u);
  test::expect_same_losses(fits);
  // train.keep_every kept the checkpoints of steps 4 and 8 (one from each invocation), and the
  // log's wall seconds go on counting across the resume.
  for (const int step : {4, 8}) {
    const fs::path kept = root / "split" / ("checkpoint-" + std::to_string(step) + ".pt");
    ASSERT_TRUE(fs::exists(kept)) << kept;
    EXPECT_EQ(read_checkpoint_info(kept).step, step);
  }
  EXPECT_FALSE(fs::exists(root / "split" / "checkpoint-3.pt"));
  std::ifstream log(root / "split" / "log.csv");
  std::string line;
  std::getline(log, line);
  EXPECT_EQ(line.substr(line.rfind(',') + 1), "wall_s");
  double previous = 0;
  int rows = 0;
  while (std::getline(log, line)) {
    const double wall = std::stod(line.substr(line.rfind(',') + 1));
    EXPECT_GT(wall, 0) << line;
    EXPECT_GE(wall, previous) << line;
    previous = wall;
    ++rows;
  }
  EXPECT_EQ(rows, 8);
  // Resuming with another training configuration is refused, naming the checkpoint.
  TrainConfig other = straight;
  other.run.out = (root / "split").string();
  other.run.keep_every = 4;
  other.model.anchors = 4;
  other.recompute_anchors = true;
  FitOptions resume;
  resume.progress = false;
  resume.resume = true;
  try {
    fit(other, resume);
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("checkpoint.pt"), std::string::npos) << e.what();
  }
}

TEST(Fit, NanLossStopsWithAClearError) {
  TrainConfig c = test::tiny_config(test::fresh_dir());
  c.loss.mask = std::numeric_limits<double>::quiet_NaN();
  FitOptions options;
  options.progress = false;
  try {
    fit(c, options);
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("step 1"), std::string::npos) << what;
    EXPECT_NE(what.find("finite loss"), std::string::npos) << what;
  }
  EXPECT_FALSE(fs::exists(fs::path(c.run.out) / "checkpoint.pt"));
}

TEST(Config, UnknownKeysAndBadValuesAreErrorsNamingTheKey) {
  const auto message = [](const std::string& yaml, std::vector<std::string> sets = {}) {
    try {
      parse_config(yaml, "my.yaml", sets);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("model: {presett: cpu}").find("model.presett"), std::string::npos);
  EXPECT_NE(message("train: {steps: many}").find("train.steps"), std::string::npos);
  EXPECT_NE(message("modle: {}").find("modle"), std::string::npos);
  EXPECT_NE(message("model: {coordinates: polar}").find("model.coordinates"), std::string::npos);
  EXPECT_NE(message("", {"optim.lrr=1"}).find("optim.lrr"), std::string::npos);
  // SITE's z from the input depth needs the input's z in SITE's units.
  const std::string site_z = message("model: {site_z: input_depth, xyz_input: absolute}");
  EXPECT_NE(site_z.find("model.site_z"), std::string::npos) << site_z;
  EXPECT_NE(site_z.find("found input_depth with xyz_input absolute and xyz_scale_mm 1000"),
            std::string::npos)
      << site_z;
  EXPECT_NE(message("model: {site_z: input_depth, xyz_input: zoom}").find("no error"),
            std::string::npos);
  EXPECT_TRUE(parse_config("model: {site_z: input_depth, xyz_input: zoom}", "my.yaml")
                  .model.site_z_from_depth);
  const TrainConfig rotated =
      parse_config("model: {site_z: input_depth_rotated, xyz_input: zoom}", "my.yaml");
  EXPECT_TRUE(rotated.model.site_z_from_depth && rotated.model.site_z_rotated);
  EXPECT_NE(config_to_yaml(rotated).find("site_z: input_depth_rotated"), std::string::npos);
  EXPECT_NE(message("model: {site_z: rotated}").find("found 'rotated'"), std::string::npos);
  EXPECT_NE(message("").find("no error"), std::string::npos);
  // --set overrides, and the resolved YAML parses back to the same configuration.
  const TrainConfig c = parse_config("model: {preset: paper}", "my.yaml",
                                     {"model.anchors=16", "optim.name=adamw", "train.steps=7"});
  EXPECT_EQ(c.model.anchors, 16);
  EXPECT_EQ(c.model.input_size, 256);
  EXPECT_EQ(c.optim.kind, OptimizerKind::kAdamW);
  EXPECT_EQ(c.run.steps, 7);
  EXPECT_EQ(config_to_yaml(parse_config(config_to_yaml(c), "resolved")), config_to_yaml(c));
}

TEST(Cli, BadConfigExitsNonZeroNamingFileAndKey) {
  const fs::path dir = test::fresh_dir();
  std::ofstream(dir / "bad.yaml") << "train: {stepz: 3}\n";
  const rdpn::test::ShellOutcome outcome = rdpn::test::run_shell(
      std::string(RDPN_TRAIN_BINARY) + " fit --config " + (dir / "bad.yaml").string());
  const std::string& output = outcome.output;
  EXPECT_EQ(outcome.exit_code, 2) << "bad input exits with 2 (render/util/error.h)";
  EXPECT_NE(output.find("bad.yaml"), std::string::npos) << output;
  EXPECT_NE(output.find("train.stepz"), std::string::npos) << output;
}

}  // namespace
}  // namespace rdpn::train
