#pragma once
// The optimisers of the trainer, written here so that their whole state is ours to checkpoint:
//   ranger: RAdam (Liu et al. 2019, rectification threshold 5) + Lookahead (Zhang et al. 2019:
//           every k steps the slow weights move alpha of the way to the fast ones and the fast
//           ones restart there) + gradient centralisation (Yong et al. 2020: the gradient of every
//           tensor with more than one dimension minus its mean over all but the first dimension).
//           As GDR-Net's Ranger, which the paper uses.
//   adam, adamw: Kingma and Ba (L2 weight decay in the gradient) / Loshchilov and Hutter
//           (decoupled weight decay).
// And the learning-rate schedule: linear warm-up, flat, cosine decay from anneal_point.
#include <torch/torch.h>

#include <cstdint>
#include <string>
#include <vector>

namespace rdpn::train {

enum class OptimizerKind { kRanger, kAdam, kAdamW };
OptimizerKind parse_optimizer_kind(const std::string& text, const std::string& where);
std::string to_string(OptimizerKind kind);

struct OptimizerOptions {
  OptimizerKind kind = OptimizerKind::kRanger;
  double lr = 1e-4;
  double beta1 = 0.95, beta2 = 0.999;  // Ranger's; Adam's usual are 0.9, 0.999
  double eps = 1e-5;
  double weight_decay = 0;
  int lookahead_k = 6;                  // ranger only
  double lookahead_alpha = 0.5;         // ranger only
  bool gradient_centralisation = true;  // ranger only
};

struct ScheduleOptions {
  int64_t warmup_steps = 1000;
  double warmup_factor = 0.001;  // lr factor at step 0, rising linearly to 1
  double anneal_point = 0.72;    // cosine decay starts at this fraction of the steps
  double min_factor = 0.0;       // lr factor at the last step
};

/// Learning rate of update `step` (0-based) of `total`.
double learning_rate(double base_lr, const ScheduleOptions& schedule, int64_t step, int64_t total);

class Optimizer {
 public:
  Optimizer(std::vector<torch::Tensor> parameters, const OptimizerOptions& options);
  void zero_grad();
  /// One update of every parameter with a gradient, at learning rate `lr`.
  void step(double lr);
  int64_t step_count() const { return step_; }
  /// The whole state (moments, slow weights, step), under "optimizer/..." keys.
  void save(torch::serialize::OutputArchive& archive) const;
  /// Restores what save() wrote; throws rdpn::Error if it does not match these parameters.
  void load(torch::serialize::InputArchive& archive);
  /// A checksum of the whole state save() writes (tensor_checksum.h).
  uint64_t checksum() const;

 private:
  struct State {
    torch::Tensor exp_avg, exp_avg_sq, slow;
  };
  OptimizerOptions options_;
  std::vector<torch::Tensor> parameters_;
  std::vector<State> state_;
  int64_t step_ = 0;
};

}  // namespace rdpn::train
