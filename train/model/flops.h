#pragma once
// Counting the FLOPs of a forward pass: every convolution and linear layer of the network runs
// through the helpers below, which add 2 x multiply-accumulates to the active counter (if any).
#include <torch/torch.h>

namespace rdpn::train {

/// While alive, the calling thread's counted layers add their FLOPs to `*total`.
class FlopCounter {
 public:
  explicit FlopCounter(double* total) : previous_(active()) { active() = total; }
  ~FlopCounter() { active() = previous_; }
  FlopCounter(const FlopCounter&) = delete;
  FlopCounter& operator=(const FlopCounter&) = delete;
  static double*& active() {
    thread_local double* counter = nullptr;
    return counter;
  }

 private:
  double* previous_;
};

inline torch::Tensor counted(torch::nn::Conv2d& conv, const torch::Tensor& x) {
  auto y = conv->forward(x);
  if (double* total = FlopCounter::active()) {
    const auto& o = conv->options;
    const auto& k = *o.kernel_size();
    *total += 2.0 * y.numel() * (o.in_channels() / o.groups()) * k[0] * k[1];
  }
  return y;
}

inline torch::Tensor counted(torch::nn::ConvTranspose2d& conv, const torch::Tensor& x) {
  auto y = conv->forward(x);
  if (double* total = FlopCounter::active()) {
    const auto& o = conv->options;
    const auto& k = *o.kernel_size();
    *total += 2.0 * x.numel() * o.out_channels() * k[0] * k[1];
  }
  return y;
}

inline torch::Tensor counted(torch::nn::Linear& linear, const torch::Tensor& x) {
  auto y = linear->forward(x);
  if (double* total = FlopCounter::active())
    *total += 2.0 * y.numel() * linear->options.in_features();
  return y;
}

}  // namespace rdpn::train
