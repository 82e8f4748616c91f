#pragma once
// Data-parallel training over PyTorch's c10d: one process per rank, gradients averaged every
// step with ProcessGroupGloo over a TCPStore rendezvous (torchrun's conventions). CUDA tensors
// are reduced through host memory (ProcessGroupNCCL is not wired in yet). The world comes
// from torchrun's environment:
//   RANK, WORLD_SIZE        this process's rank in [0, WORLD_SIZE)
//   LOCAL_RANK              its rank on this machine (defaults to RANK)
//   MASTER_ADDR, MASTER_PORT  where rank 0 serves the rendezvous store (default 127.0.0.1:29500)
//   RDPN_DIST_TIMEOUT_S     seconds a rendezvous or collective may wait (default 300)
// Without WORLD_SIZE (or with WORLD_SIZE=1) training is one process and nothing here runs.
// Every collective that fails (a rank died, the store went away, the timeout passed) throws
// rdpn::Error naming this rank and what it waited for, so the other ranks stop instead of hanging.
#include <torch/torch.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

namespace rdpn::train {

struct WorldOptions {
  int rank = 0;
  int world_size = 1;
  int local_rank = 0;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  std::chrono::seconds timeout{300};

  bool distributed() const { return world_size > 1; }
  bool is_root() const { return rank == 0; }
};

/// The world of this process from the environment above; throws rdpn::Error naming the variable,
/// what it must be and what it is (WORLD_SIZE=0, RANK >= WORLD_SIZE, a port out of range, ...).
WorldOptions world_from_environment();

/// The process group of a distributed run (no-op methods for a world of one).
class DataParallel {
 public:
  /// Joins the world: rank 0 serves the store at MASTER_ADDR:MASTER_PORT, every rank connects
  /// and the Gloo group forms. Throws rdpn::Error when the rendezvous fails within the timeout
  /// (e.g. a MASTER_ADDR nobody answers).
  explicit DataParallel(const WorldOptions& world);
  ~DataParallel();
  DataParallel(const DataParallel&) = delete;
  DataParallel& operator=(const DataParallel&) = delete;

  const WorldOptions& world() const { return world_; }

  /// Every rank's `tensors` become rank 0's (in place; the same shapes on every rank).
  void broadcast_from_root(const std::vector<torch::Tensor>& tensors, const char* what);
  /// Every rank's `tensors` become their mean over the ranks (in place), bitwise the same on
  /// every rank. Float tensors of one dtype; they are reduced as one flat buffer.
  void average(const std::vector<torch::Tensor>& tensors, const char* what);
  /// The gradients of `parameters` averaged over the ranks. A parameter that has a gradient on
  /// some rank but not on this one takes zeros here first; one without a gradient anywhere keeps
  /// none (as a single process computing every rank's part would have it).
  void average_gradients(const std::vector<torch::Tensor>& parameters);
  /// True when `value` is the same on every rank (true for one process).
  bool same_on_every_rank(uint64_t value, const char* what);

 private:
  struct Group;
  WorldOptions world_;
  std::unique_ptr<Group> group_;
};

}  // namespace rdpn::train
