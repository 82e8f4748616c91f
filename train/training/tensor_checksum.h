#pragma once
// Checksums of tensor contents, for checkpoints: a flipped byte inside a saved tensor must not
// load silently.
#include <torch/torch.h>

#include <cstdint>
#include <string>

namespace rdpn::train {

/// Folds `name`, the dtype, the shape and the bytes of `tensor` (contiguous, on the CPU) into
/// `hash` (64-bit, word-wise multiply-xor; not cryptographic).
void fold_tensor(uint64_t& hash, const std::string& name, const torch::Tensor& tensor);

/// The checksum of a module's named parameters and buffers, in their order.
uint64_t module_checksum(const torch::nn::Module& module);
/// The same over its named parameters alone.
uint64_t parameter_checksum(const torch::nn::Module& module);

}  // namespace rdpn::train
