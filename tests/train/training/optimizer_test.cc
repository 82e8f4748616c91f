// Ranger / Adam / AdamW and the learning-rate schedule.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "train/training/optimizer.h"

namespace rdpn::train {
namespace {

TEST(Schedule, WarmUpFlatCosine) {
  ScheduleOptions s;
  s.warmup_steps = 10;
  s.warmup_factor = 0.1;
  s.anneal_point = 0.72;
  EXPECT_NEAR(learning_rate(1.0, s, 0, 100), 0.1, 1e-12);
  EXPECT_NEAR(learning_rate(1.0, s, 5, 100), 0.55, 1e-12);
  EXPECT_NEAR(learning_rate(1.0, s, 10, 100), 1.0, 1e-12);
  EXPECT_NEAR(learning_rate(1.0, s, 71, 100), 1.0, 1e-12);
  EXPECT_NEAR(learning_rate(1.0, s, 86, 100), 0.5, 1e-12);  // half way through the decay
  EXPECT_NEAR(learning_rate(1.0, s, 100, 100), 0.0, 1e-12);
}

TEST(Optimizer, AdamFirstStepIsLrTimesSign) {
  auto p = torch::tensor({1.0, -2.0}, torch::kFloat64).requires_grad_(true);
  OptimizerOptions o;
  o.kind = OptimizerKind::kAdam;
  o.beta1 = 0.9;
  o.eps = 1e-12;
  Optimizer opt({p}, o);
  (p * torch::tensor({3.0, -5.0}, torch::kFloat64)).sum().backward();
  opt.step(0.1);
  EXPECT_NEAR(p[0].item<double>(), 0.9, 1e-9);   // grad +3: -lr
  EXPECT_NEAR(p[1].item<double>(), -1.9, 1e-9);  // grad -5: +lr
}

double minimise(OptimizerKind kind, bool centralise, int steps, torch::Tensor* weights = nullptr) {
  torch::manual_seed(0);
  auto w = torch::randn({4, 3}, torch::kFloat64).requires_grad_(true);
  const auto target = torch::randn({4, 3}, torch::kFloat64);
  if (weights) *weights = w.detach().clone();
  OptimizerOptions o;
  o.kind = kind;
  o.gradient_centralisation = centralise;
  Optimizer opt({w}, o);
  double loss_value = 0;
  for (int i = 0; i < steps; ++i) {
    opt.zero_grad();
    auto loss = (w - target).pow(2).sum();
    loss_value = loss.item<double>();
    loss.backward();
    opt.step(0.05);
  }
  if (weights) *weights = w.detach().clone() - *weights;  // the total update
  return loss_value;
}

TEST(Optimizer, EveryKindMinimisesAQuadratic) {
  for (const auto kind : {OptimizerKind::kRanger, OptimizerKind::kAdam, OptimizerKind::kAdamW}) {
    const double start = minimise(kind, false, 1), end = minimise(kind, false, 300);
    EXPECT_LT(end, 0.05 * start) << to_string(kind);
  }
}

TEST(Optimizer, GradientCentralisationKeepsRowMeans) {
  // Ranger's gradient centralisation removes each row's mean from the gradient of a matrix. In
  // RAdam's first steps (variance not yet rectified: SMA <= 5, steps 1 to 5 at beta2 0.999) the
  // update is the momentum itself, so the updates have zero row means (up to rounding).
  torch::Tensor update;
  minimise(OptimizerKind::kRanger, true, 4, &update);
  EXPECT_GT(update.abs().max().item<double>(), 1e-3);
  EXPECT_LT(update.mean(1).abs().max().item<double>(), 1e-12);
}

TEST(Optimizer, SaveLoadContinuesIdentically) {
  torch::manual_seed(1);
  const auto init = torch::randn({5, 2});
  const auto run = [&](int first, int second, bool reload) {
    auto w = init.clone().requires_grad_(true);
    Optimizer opt({w}, OptimizerOptions{});
    const auto step = [&](int i) {
      opt.zero_grad();
      (w * w * (i + 1)).sum().backward();
      opt.step(0.01);
    };
    for (int i = 0; i < first; ++i) step(i);
    if (reload) {
      torch::serialize::OutputArchive out;
      opt.save(out);
      std::ostringstream stream;
      out.save_to(stream);
      auto w2 = w.detach().clone().requires_grad_(true);
      Optimizer restored({w2}, OptimizerOptions{});
      torch::serialize::InputArchive in;
      std::istringstream input(stream.str());
      in.load_from(input);
      restored.load(in);
      EXPECT_EQ(restored.step_count(), first);
      for (int i = first; i < first + second; ++i) {
        restored.zero_grad();
        (w2 * w2 * (i + 1)).sum().backward();
        restored.step(0.01);
      }
      return w2.detach().clone();
    }
    for (int i = first; i < first + second; ++i) step(i);
    return w.detach().clone();
  };
  // 7 + 8 steps cross lookahead syncs (k = 6) on both sides of the reload.
  EXPECT_TRUE(torch::equal(run(7, 8, false), run(7, 8, true)));
}

}  // namespace
}  // namespace rdpn::train
