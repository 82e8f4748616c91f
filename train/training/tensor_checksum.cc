#include "train/training/tensor_checksum.h"

#include <cstring>

namespace rdpn::train {
namespace {

constexpr uint64_t kPrime = 0x100000001B3ull;

void fold_bytes(uint64_t& hash, const void* data, size_t size) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  size_t i = 0;
  for (; i + 8 <= size; i += 8) {
    uint64_t word;
    std::memcpy(&word, bytes + i, 8);
    hash = (hash ^ word) * kPrime;
    hash ^= hash >> 29;
  }
  for (; i < size; ++i) hash = (hash ^ bytes[i]) * kPrime;
}

}  // namespace

void fold_tensor(uint64_t& hash, const std::string& name, const torch::Tensor& tensor) {
  fold_bytes(hash, name.data(), name.size());
  if (!tensor.defined()) return;
  const torch::Tensor cpu = tensor.detach().to(torch::kCPU).contiguous();
  const int8_t dtype = static_cast<int8_t>(cpu.scalar_type());
  fold_bytes(hash, &dtype, 1);
  for (const int64_t size : cpu.sizes()) fold_bytes(hash, &size, sizeof(size));
  fold_bytes(hash, cpu.data_ptr(), cpu.numel() * cpu.element_size());
}

uint64_t module_checksum(const torch::nn::Module& module) {
  uint64_t hash = 0xCBF29CE484222325ull;
  for (const auto& item : module.named_parameters()) fold_tensor(hash, item.key(), item.value());
  for (const auto& item : module.named_buffers()) fold_tensor(hash, item.key(), item.value());
  return hash;
}

uint64_t parameter_checksum(const torch::nn::Module& module) {
  uint64_t hash = 0xCBF29CE484222325ull;
  for (const auto& item : module.named_parameters()) fold_tensor(hash, item.key(), item.value());
  return hash;
}

}  // namespace rdpn::train
