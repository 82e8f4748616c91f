#pragma once
// The arithmetic the network's forward pass runs in: fp32, or bf16 by LibTorch's CPU autocast
// (convolutions and linear layers on bf16 copies of the weights, accumulating as oneDNN does;
// the CPUs with AVX-512 BF16 run them about 1.5 times as fast, scripts/bench_cpu_precision.sh).
// Parameters, gradients, optimiser state, losses and pose decoding stay fp32 either way.
#include <string>

#include "train/model/net.h"

namespace rdpn::train {

enum class Precision { kFp32, kBf16 };

/// "fp32" or "bf16" -> the precision; throws rdpn::Error naming `where` for anything else.
Precision parse_precision(const std::string& text, const std::string& where);
/// "fp32" or "bf16".
const char* to_string(Precision precision);

/// While alive with kBf16: CPU autocast to bf16 on this thread, GroupNorm computed in fp32 on
/// its input cast up and cast back (LibTorch 1.13's CPU group_norm takes no bf16 input with
/// fp32 weights). Autocast's bf16 weight copies live until the outermost guard ends, so one
/// guard must not span an optimiser step. Restores the previous state on exit. A no-op with
/// kFp32.
class PrecisionGuard {
 public:
  explicit PrecisionGuard(Precision precision);
  ~PrecisionGuard();
  PrecisionGuard(const PrecisionGuard&) = delete;
  PrecisionGuard& operator=(const PrecisionGuard&) = delete;

 private:
  bool on_;
  bool was_enabled_ = false;
  int was_dtype_ = 0;  // at::ScalarType of the previous autocast dtype
};

/// `out` with every defined map in fp32 (autocast leaves convolution outputs in bf16).
NetOutput output_in_fp32(const NetOutput& out);

/// net->forward(input) under `precision`, its outputs in fp32.
NetOutput forward_in(RdpnNet& net, const NetInput& input, Precision precision);

/// net->predict_pose(maps, input, out) under `precision`, rot6d and site in fp32.
void predict_pose_in(RdpnNet& net, const PoseMaps& maps, const NetInput& input, NetOutput* out,
                     Precision precision);

}  // namespace rdpn::train
