// libFuzzer target: the checkpoint reader (train/training/checkpoint.h) as `rdpn-train eval`
// and a resumed `rdpn-train fit` call it: read_checkpoint_info, then load_checkpoint into a
// "tiny" network with and without its optimiser. LibTorch is Debian's (not instrumented).
// Expected: the checkpoint or rdpn::Error.
//
// LibTorch's unpickler reserves whatever length a pickle opcode claims (up to 4 GB for a 32-bit
// length, more for a 64-bit one) before it finds the data missing. This target therefore
// replaces the global operator new of the process (LibTorch's calls included) with one that
// throws std::bad_alloc above kMaxAllocation, as a machine without that memory would: the loader
// must report the failure as rdpn::Error, like any other unreadable checkpoint.
#include <torch/torch.h>

#include <cstdlib>
#include <new>

#include "tests/fuzz/fuzz_common.h"
#include "train/model/net.h"
#include "train/training/checkpoint.h"
#include "train/training/optimizer.h"

namespace {

constexpr size_t kMaxAllocation = size_t{1} << 30;

void* allocate(size_t size, size_t alignment) {
  if (size > kMaxAllocation) return nullptr;
  if (size == 0) size = 1;
  if (alignment <= alignof(std::max_align_t)) return std::malloc(size);
  void* p = nullptr;
  return posix_memalign(&p, alignment, size) == 0 ? p : nullptr;
}

void* allocate_or_throw(size_t size, size_t alignment) {
  void* p = allocate(size, alignment);
  if (!p) throw std::bad_alloc();
  return p;
}

}  // namespace

// Every form of the global operator new and delete (ASan's are then not linked).
void* operator new(size_t n) {
  return allocate_or_throw(n, 0);
}
void* operator new[](size_t n) {
  return allocate_or_throw(n, 0);
}
void* operator new(size_t n, const std::nothrow_t&) noexcept {
  return allocate(n, 0);
}
void* operator new[](size_t n, const std::nothrow_t&) noexcept {
  return allocate(n, 0);
}
void* operator new(size_t n, std::align_val_t a) {
  return allocate_or_throw(n, static_cast<size_t>(a));
}
void* operator new[](size_t n, std::align_val_t a) {
  return allocate_or_throw(n, static_cast<size_t>(a));
}
void* operator new(size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return allocate(n, static_cast<size_t>(a));
}
void* operator new[](size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return allocate(n, static_cast<size_t>(a));
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete(void* p, size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete(void* p, size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, size_t, std::align_val_t) noexcept {
  std::free(p);
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static rdpn::train::RdpnNet net = [] {
    torch::set_num_threads(1);
    return rdpn::train::RdpnNet(rdpn::train::NetOptions::preset("tiny"));
  }();
  static rdpn::train::Optimizer optimizer(net->parameters(), rdpn::train::OptimizerOptions{});
  const auto file = rdpn::fuzz::write_input("checkpoint.pt", data, size);
  rdpn::fuzz::expect_ok_or_error([&] { rdpn::train::read_checkpoint_info(file); });
  rdpn::fuzz::expect_ok_or_error([&] { rdpn::train::load_checkpoint(file, net, nullptr); });
  rdpn::fuzz::expect_ok_or_error([&] { rdpn::train::load_checkpoint(file, net, &optimizer); });
  return 0;
}
