// The network's bf16 forward pass by CPU autocast (train/model/precision.h): outputs in fp32
// within a small fraction of fp32's, GroupNorm runs (LibTorch 1.13's CPU autocast alone rejects
// it), the autocast state is restored, and the settings that select it are checked; a tiny
// training run in bf16 lowers its loss as fp32 does.
#include <ATen/autocast_mode.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "render/util/error.h"
#include "tests/train/test_data.h"
#include "train/model/precision.h"
#include "train/training/config.h"
#include "train/training/trainer.h"

namespace rdpn::train {
namespace {

std::vector<torch::Tensor> maps_of(const NetOutput& out) {
  return {out.mask_out, out.coordinates, out.region_logit, out.rot6d, out.site};
}

TEST(Precision, Bf16ForwardIsFp32WithinTwoPercentAndReturnsFp32) {
  torch::manual_seed(0);
  const NetOptions o = NetOptions::preset("tiny");
  RdpnNet net(o);
  net->eval();
  NetInput input = zero_input(o, 2);
  input.rgb.uniform_();
  input.xyz_fuse.uniform_();
  input.xyz_out.uniform_();
  input.uv.uniform_();
  input.anchors.uniform_(-0.5, 0.5);
  torch::NoGradGuard no_grad;
  const NetOutput fp32 = forward_in(net, input, Precision::kFp32);
  const NetOutput bf16 = forward_in(net, input, Precision::kBf16);
  EXPECT_FALSE(at::autocast::is_cpu_enabled()) << "the guard left autocast on";
  const auto a = maps_of(fp32), b = maps_of(bf16);
  double largest_difference = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(b[i].scalar_type(), torch::kFloat32) << "output " << i;
    ASSERT_EQ(b[i].sizes(), a[i].sizes()) << "output " << i;
    const double scale = a[i].abs().max().item<double>();
    const double difference = (a[i] - b[i]).abs().max().item<double>();
    largest_difference = std::max(largest_difference, difference);
    EXPECT_LE(difference, 0.02 * scale + 1e-4) << "output " << i << " of scale " << scale;
  }
  // bf16 was really used: its 8-bit mantissa changes the outputs.
  EXPECT_GT(largest_difference, 0.0);
  std::printf("bf16 against fp32: largest output difference %.3g\n", largest_difference);
}

TEST(Precision, GuardsNestAndRestoreTheAutocastState) {
  ASSERT_FALSE(at::autocast::is_cpu_enabled());
  {
    PrecisionGuard outer(Precision::kBf16);
    EXPECT_TRUE(at::autocast::is_cpu_enabled());
    EXPECT_EQ(at::autocast::get_autocast_cpu_dtype(), at::kBFloat16);
    {
      PrecisionGuard inner(Precision::kBf16);
      PrecisionGuard none(Precision::kFp32);
      EXPECT_TRUE(at::autocast::is_cpu_enabled());
      // GroupNorm of a bf16 input with fp32 weights: computed, in the input's dtype.
      auto norm = torch::nn::GroupNorm(torch::nn::GroupNormOptions(2, 4));
      const torch::Tensor x = torch::randn({1, 4, 3, 3}).to(torch::kBFloat16);
      EXPECT_EQ(norm->forward(x).scalar_type(), torch::kBFloat16);
    }
    EXPECT_TRUE(at::autocast::is_cpu_enabled());
  }
  EXPECT_FALSE(at::autocast::is_cpu_enabled());
}

TEST(Precision, SettingsAreCheckedAndNamed) {
  EXPECT_EQ(parse_precision("bf16", "x"), Precision::kBf16);
  EXPECT_STREQ(to_string(Precision::kBf16), "bf16");
  try {
    parse_precision("fp16", "--precision");
    ADD_FAILURE() << "fp16 accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "--precision: expected fp32 or bf16, found 'fp16'");
  }
  const auto message = [](const std::vector<std::string>& sets) {
    try {
      parse_config("", "my.yaml", sets);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({"train.precision=fp16"}).find("train.precision"), std::string::npos);
  EXPECT_NE(message({"train.precision=bf16", "train.device=cuda"}).find("bf16 is CPU autocast"),
            std::string::npos);
  EXPECT_EQ(parse_config("", "my.yaml", {"train.precision=bf16"}).run.precision, "bf16");
}

TEST(Precision, TinyTrainingInBf16LowersTheLoss) {
  TrainConfig c = test::tiny_config(test::fresh_dir());
  c.run.steps = 60;
  c.optim.lr = 0.004;
  c.run.checkpoint_every = 1000;
  c.run.precision = "bf16";
  FitOptions options;
  options.progress = false;
  const FitResult result = fit(c, options);
  ASSERT_EQ(result.total_losses.size(), 60u);
  const double first = result.total_losses.front(), last = result.total_losses.back();
  std::printf("bf16 training: total loss %.4f -> %.4f\n", first, last);
  EXPECT_LT(last, 0.5 * first);
}

}  // namespace
}  // namespace rdpn::train
