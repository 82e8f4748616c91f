#include "train/training/optimizer.h"

#include <cmath>

#include "render/util/error.h"
#include "train/training/tensor_checksum.h"

namespace rdpn::train {

OptimizerKind parse_optimizer_kind(const std::string& text, const std::string& where) {
  if (text == "ranger") return OptimizerKind::kRanger;
  if (text == "adam") return OptimizerKind::kAdam;
  if (text == "adamw") return OptimizerKind::kAdamW;
  throw_input_error("", where, "ranger, adam or adamw", text);
}

std::string to_string(OptimizerKind kind) {
  return kind == OptimizerKind::kRanger ? "ranger"
         : kind == OptimizerKind::kAdam ? "adam"
                                        : "adamw";
}

double learning_rate(double base_lr, const ScheduleOptions& schedule, int64_t step, int64_t total) {
  double factor = 1.0;
  if (step < schedule.warmup_steps) {
    const double alpha = static_cast<double>(step) / schedule.warmup_steps;
    factor = schedule.warmup_factor * (1 - alpha) + alpha;
  }
  const double anneal_start = schedule.anneal_point * total;
  if (step >= anneal_start && total > anneal_start) {
    const double progress = std::min(1.0, (step - anneal_start) / (total - anneal_start));
    factor *=
        schedule.min_factor + (1 - schedule.min_factor) * 0.5 * (1 + std::cos(M_PI * progress));
  }
  return base_lr * factor;
}

Optimizer::Optimizer(std::vector<torch::Tensor> parameters, const OptimizerOptions& options)
    : options_(options), parameters_(std::move(parameters)) {
  torch::NoGradGuard no_grad;
  for (const auto& p : parameters_) {
    State s;
    s.exp_avg = torch::zeros_like(p);
    s.exp_avg_sq = torch::zeros_like(p);
    if (options_.kind == OptimizerKind::kRanger) s.slow = p.detach().clone();
    state_.push_back(std::move(s));
  }
}

void Optimizer::zero_grad() {
  for (auto& p : parameters_) {
    if (p.mutable_grad().defined()) {
      p.mutable_grad().detach_();
      p.mutable_grad().zero_();
    }
  }
}

void Optimizer::step(double lr) {
  torch::NoGradGuard no_grad;
  ++step_;
  const double b1 = options_.beta1, b2 = options_.beta2;
  const double bias1 = 1 - std::pow(b1, step_), bias2 = 1 - std::pow(b2, step_);
  const bool ranger = options_.kind == OptimizerKind::kRanger;
  // RAdam's rectification (the same for every tensor at a given step).
  const double sma_max = 2 / (1 - b2) - 1;
  const double sma = sma_max - 2 * step_ * std::pow(b2, step_) / bias2;
  const bool rectified = !ranger || sma > 5;
  double step_size = 1.0 / bias1;
  if (ranger && rectified) {
    step_size =
        std::sqrt(bias2 * (sma - 4) / (sma_max - 4) * (sma - 2) / sma * sma_max / (sma_max - 2)) /
        bias1;
  }
  for (size_t i = 0; i < parameters_.size(); ++i) {
    auto& p = parameters_[i];
    if (!p.grad().defined()) continue;
    auto grad = p.grad().clone();
    State& s = state_[i];
    if (options_.kind == OptimizerKind::kAdam && options_.weight_decay != 0)
      grad.add_(p, options_.weight_decay);
    if (ranger && options_.gradient_centralisation && grad.dim() > 1) {
      std::vector<int64_t> dims;
      for (int64_t d = 1; d < grad.dim(); ++d) dims.push_back(d);
      grad.sub_(grad.mean(dims, true));
    }
    s.exp_avg.mul_(b1).add_(grad, 1 - b1);
    s.exp_avg_sq.mul_(b2).addcmul_(grad, grad, 1 - b2);
    if (options_.kind != OptimizerKind::kAdam && options_.weight_decay != 0)
      p.mul_(1 - lr * options_.weight_decay);
    if (ranger) {
      if (rectified) {
        p.addcdiv_(s.exp_avg, s.exp_avg_sq.sqrt().add_(options_.eps), -step_size * lr);
      } else {
        p.add_(s.exp_avg, -step_size * lr);
      }
      if (step_ % options_.lookahead_k == 0) {
        s.slow.add_(p - s.slow, options_.lookahead_alpha);
        p.copy_(s.slow);
      }
    } else {
      const auto denominator = (s.exp_avg_sq / bias2).sqrt().add_(options_.eps);
      p.addcdiv_(s.exp_avg, denominator, -lr / bias1);
    }
  }
}

void Optimizer::save(torch::serialize::OutputArchive& archive) const {
  archive.write("optimizer/step", torch::tensor(step_, torch::kInt64));
  for (size_t i = 0; i < state_.size(); ++i) {
    const std::string key = "optimizer/" + std::to_string(i) + "/";
    archive.write(key + "exp_avg", state_[i].exp_avg, true);
    archive.write(key + "exp_avg_sq", state_[i].exp_avg_sq, true);
    if (state_[i].slow.defined()) archive.write(key + "slow", state_[i].slow, true);
  }
}

uint64_t Optimizer::checksum() const {
  uint64_t hash = 0xCBF29CE484222325ull;
  fold_tensor(hash, "optimizer/step", torch::tensor(step_, torch::kInt64));
  for (size_t i = 0; i < state_.size(); ++i) {
    const std::string key = "optimizer/" + std::to_string(i) + "/";
    fold_tensor(hash, key + "exp_avg", state_[i].exp_avg);
    fold_tensor(hash, key + "exp_avg_sq", state_[i].exp_avg_sq);
    fold_tensor(hash, key + "slow", state_[i].slow);
  }
  return hash;
}

void Optimizer::load(torch::serialize::InputArchive& archive) {
  torch::NoGradGuard no_grad;
  torch::Tensor step;
  archive.read("optimizer/step", step, true);
  step_ = step.item<int64_t>();
  for (size_t i = 0; i < state_.size(); ++i) {
    const std::string key = "optimizer/" + std::to_string(i) + "/";
    const auto read = [&](const std::string& name, torch::Tensor& into) {
      torch::Tensor value;
      archive.read(key + name, value, true);
      if (!value.sizes().equals(into.sizes()))
        throw_input_error("checkpoint", key + name, "the shape of the model's parameter",
                          "another shape");
      into.copy_(value);
    };
    read("exp_avg", state_[i].exp_avg);
    read("exp_avg_sq", state_[i].exp_avg_sq);
    if (state_[i].slow.defined()) read("slow", state_[i].slow);
  }
}

}  // namespace rdpn::train
