// PrecisionGuard: CPU autocast to bf16 with an fp32 GroupNorm (precision.h).
#include "train/model/precision.h"

#include <ATen/autocast_mode.h>
#include <torch/library.h>

#include <mutex>

#include "render/util/error.h"

namespace rdpn::train {
namespace {

/// aten::group_norm under CPU autocast: computed in fp32, returned in the input's dtype.
torch::Tensor group_norm_in_fp32(const torch::Tensor& input, int64_t groups,
                                 const c10::optional<torch::Tensor>& weight,
                                 const c10::optional<torch::Tensor>& bias, double eps,
                                 bool cudnn_enabled) {
  c10::impl::ExcludeDispatchKeyGuard no_autocast(c10::DispatchKey::AutocastCPU);
  if (input.scalar_type() == torch::kFloat32) {
    return at::group_norm(input, groups, weight, bias, eps, cudnn_enabled);
  }
  return at::group_norm(input.to(torch::kFloat32), groups, weight, bias, eps, cudnn_enabled)
      .to(input.scalar_type());
}

/// Registers group_norm_in_fp32 as aten::group_norm's AutocastCPU kernel, once per process (a
/// registration at namespace scope in a static library could be dropped by the linker).
void register_group_norm_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    static torch::Library library(torch::Library::IMPL, "aten", c10::DispatchKey::AutocastCPU,
                                  __FILE__, __LINE__);
    library.impl("group_norm", TORCH_FN(group_norm_in_fp32));
  });
}

}  // namespace

Precision parse_precision(const std::string& text, const std::string& where) {
  if (text == "fp32") return Precision::kFp32;
  if (text == "bf16") return Precision::kBf16;
  throw_input_error(where, "", "fp32 or bf16", "'" + text + "'");
}

const char* to_string(Precision precision) {
  return precision == Precision::kBf16 ? "bf16" : "fp32";
}

PrecisionGuard::PrecisionGuard(Precision precision) : on_(precision == Precision::kBf16) {
  if (!on_) return;
  register_group_norm_once();
  was_enabled_ = at::autocast::is_cpu_enabled();
  was_dtype_ = static_cast<int>(at::autocast::get_autocast_cpu_dtype());
  at::autocast::set_autocast_cpu_dtype(at::kBFloat16);
  at::autocast::set_cpu_enabled(true);
  at::autocast::increment_nesting();
}

PrecisionGuard::~PrecisionGuard() {
  if (!on_) return;
  if (at::autocast::decrement_nesting() == 0) at::autocast::clear_cache();
  at::autocast::set_cpu_enabled(was_enabled_);
  at::autocast::set_autocast_cpu_dtype(static_cast<at::ScalarType>(was_dtype_));
}

NetOutput output_in_fp32(const NetOutput& out) {
  NetOutput f = out;
  for (torch::Tensor* t :
       {&f.mask_out, &f.mask, &f.mask_prob, &f.coordinates, &f.region_logit, &f.rot6d, &f.site}) {
    if (t->defined() && t->scalar_type() != torch::kFloat32) *t = t->to(torch::kFloat32);
  }
  return f;
}

NetOutput forward_in(RdpnNet& net, const NetInput& input, Precision precision) {
  if (precision == Precision::kFp32) return net->forward(input);
  PrecisionGuard guard(precision);
  return output_in_fp32(net->forward(input));
}

void predict_pose_in(RdpnNet& net, const PoseMaps& maps, const NetInput& input, NetOutput* out,
                     Precision precision) {
  if (precision == Precision::kFp32) {
    net->predict_pose(maps, input, out);
    return;
  }
  {
    PrecisionGuard guard(precision);
    net->predict_pose(maps, input, out);
  }
  out->rot6d = out->rot6d.to(torch::kFloat32);
  out->site = out->site.to(torch::kFloat32);
}

}  // namespace rdpn::train
