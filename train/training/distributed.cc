#include "train/training/distributed.h"

#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <utility>

#include "render/util/error.h"

namespace rdpn::train {

namespace {

/// The integer value of environment variable `name`, or `fallback` when it is unset; throws
/// rdpn::Error naming it unless it is an integer in [min, max].
long long env_int(const char* name, long long fallback, long long min, long long max,
                  const std::string& meaning) {
  const char* text = std::getenv(name);
  if (!text || !*text) return fallback;
  errno = 0;
  char* end = nullptr;
  const long long value = std::strtoll(text, &end, 10);
  if (errno != 0 || *end != '\0' || value < min || value > max) {
    throw_input_error(std::string("environment variable ") + name, "", meaning,
                      std::string("\"") + text + "\"");
  }
  return value;
}

std::string env_text(const char* name, const std::string& fallback) {
  const char* text = std::getenv(name);
  return text && *text ? std::string(text) : fallback;
}

}  // namespace

WorldOptions world_from_environment() {
  WorldOptions w;
  w.world_size = static_cast<int>(
      env_int("WORLD_SIZE", 1, 1, 4096, "the number of processes, an integer >= 1"));
  const bool have_rank = std::getenv("RANK") != nullptr;
  if (w.world_size > 1 && !have_rank) {
    throw_input_error(
        "environment variable RANK", "",
        "this process's rank in [0, WORLD_SIZE) when WORLD_SIZE is " + std::to_string(w.world_size),
        "unset");
  }
  w.rank = static_cast<int>(env_int("RANK", 0, 0, INT_MAX, "a rank, an integer >= 0"));
  if (w.rank >= w.world_size) {
    throw_input_error("environment variable RANK", "",
                      "a rank in [0, " + std::to_string(w.world_size) + ") (WORLD_SIZE " +
                          std::to_string(w.world_size) + ")",
                      std::to_string(w.rank));
  }
  w.local_rank = static_cast<int>(
      env_int("LOCAL_RANK", w.rank, 0, INT_MAX, "the rank on this machine, an integer >= 0"));
  w.master_addr = env_text("MASTER_ADDR", w.master_addr);
  w.master_port =
      static_cast<int>(env_int("MASTER_PORT", w.master_port, 1, 65535, "a TCP port in [1, 65535]"));
  w.timeout = std::chrono::seconds(
      env_int("RDPN_DIST_TIMEOUT_S", w.timeout.count(), 1, 86400, "seconds in [1, 86400]"));
  return w;
}

struct DataParallel::Group {
  c10::intrusive_ptr<c10d::TCPStore> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> gloo;
};

namespace {

/// Runs a collective; any failure becomes an rdpn::Error naming the rank and what it waited for.
template <typename F>
void collective(const WorldOptions& w, const char* what, F&& run) {
  try {
    run();
  } catch (const std::exception& e) {
    std::string message = e.what();
    if (const size_t cut = message.find("\nException raised from"); cut != std::string::npos)
      message.resize(cut);
    throw Error("rank " + std::to_string(w.rank) + " of " + std::to_string(w.world_size) + ": " +
                what + " failed (another rank stopped, or none answered within " +
                std::to_string(w.timeout.count()) + " s): " + message);
  }
}

}  // namespace

DataParallel::DataParallel(const WorldOptions& world) : world_(world) {
  if (!world_.distributed()) return;
  group_ = std::make_unique<Group>();
  collective(world_, "the rendezvous at MASTER_ADDR:MASTER_PORT", [&] {
    c10d::TCPStoreOptions options;
    options.port = static_cast<uint16_t>(world_.master_port);
    options.isServer = world_.is_root();
    options.numWorkers = static_cast<size_t>(world_.world_size);
    options.waitWorkers = true;
    options.timeout = world_.timeout;
    group_->store = c10::make_intrusive<c10d::TCPStore>(world_.master_addr, options);
    auto gloo_options = c10d::ProcessGroupGloo::Options::create(world_.timeout);
    gloo_options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname(
        world_.master_addr == "localhost" ? std::string("127.0.0.1") : world_.master_addr));
    group_->gloo = c10::make_intrusive<c10d::ProcessGroupGloo>(group_->store, world_.rank,
                                                               world_.world_size, gloo_options);
  });
}

DataParallel::~DataParallel() = default;

void DataParallel::broadcast_from_root(const std::vector<torch::Tensor>& tensors,
                                       const char* what) {
  if (!world_.distributed() || tensors.empty()) return;
  collective(world_, what, [&] {
    for (const torch::Tensor& t : tensors) {
      std::vector<at::Tensor> one = {t.is_cuda() ? t.cpu() : t.contiguous()};
      group_->gloo->broadcast(one)->wait();
      torch::NoGradGuard no_grad;
      if (!one[0].is_same(t)) t.copy_(one[0]);
    }
  });
}

void DataParallel::average(const std::vector<torch::Tensor>& tensors, const char* what) {
  if (!world_.distributed() || tensors.empty()) return;
  collective(world_, what, [&] {
    std::vector<torch::Tensor> flat;
    for (const torch::Tensor& t : tensors) flat.push_back(t.detach().reshape({-1}));
    // Gloo reduces CPU tensors: CUDA ones go through host memory (NCCL is not wired in).
    const torch::Tensor joined = torch::cat(flat);
    std::vector<at::Tensor> buffer = {joined.is_cuda() ? joined.cpu() : joined};
    group_->gloo->allreduce(buffer)->wait();
    buffer[0].div_(static_cast<double>(world_.world_size));
    if (joined.is_cuda()) buffer[0] = buffer[0].to(joined.device());
    int64_t offset = 0;
    torch::NoGradGuard no_grad;
    for (const torch::Tensor& t : tensors) {
      const int64_t n = t.numel();
      t.copy_(buffer[0].narrow(0, offset, n).view_as(t));
      offset += n;
    }
  });
}

void DataParallel::average_gradients(const std::vector<torch::Tensor>& parameters) {
  if (!world_.distributed()) return;
  // Which parameters have a gradient on any rank (the same answer on every rank).
  torch::Tensor has = torch::zeros({static_cast<int64_t>(parameters.size())}, torch::kInt32);
  for (size_t i = 0; i < parameters.size(); ++i)
    has[static_cast<int64_t>(i)] = parameters[i].grad().defined() ? 1 : 0;
  collective(world_, "agreeing which gradients exist", [&] {
    std::vector<at::Tensor> buffer = {has};
    group_->gloo->allreduce(buffer)->wait();
  });
  std::vector<torch::Tensor> grads;
  for (size_t i = 0; i < parameters.size(); ++i) {
    if (has[static_cast<int64_t>(i)].item<int>() == 0) continue;
    torch::Tensor p = parameters[i];
    if (!p.grad().defined()) p.mutable_grad() = torch::zeros_like(p);
    grads.push_back(p.grad());
  }
  average(grads, "averaging the gradients");
}

bool DataParallel::same_on_every_rank(uint64_t value, const char* what) {
  if (!world_.distributed()) return true;
  int64_t bits = 0;
  static_assert(sizeof(bits) == sizeof(value));
  std::memcpy(&bits, &value, sizeof(bits));
  torch::Tensor low = torch::full({1}, bits, torch::kInt64), high = low.clone();
  collective(world_, what, [&] {
    for (auto [tensor, op] :
         {std::pair{low, c10d::ReduceOp::MIN}, std::pair{high, c10d::ReduceOp::MAX}}) {
      std::vector<at::Tensor> buffer = {tensor};
      c10d::AllreduceOptions options;
      options.reduceOp = op;
      group_->gloo->allreduce(buffer, options)->wait();
    }
  });
  return low.item<int64_t>() == high.item<int64_t>();
}

}  // namespace rdpn::train
