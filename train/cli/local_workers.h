#pragma once
// `rdpn-train fit --nproc N`: the one-machine launcher of data-parallel training
// (training/distributed.h), as torchrun --nproc_per_node would do it.
#include <string>
#include <vector>

namespace rdpn::train {

/// Runs this binary (/proc/self/exe) with `arguments` as `nproc` worker processes with torchrun's
/// environment (RANK = LOCAL_RANK = i, WORLD_SIZE = nproc, MASTER_ADDR 127.0.0.1 unless set,
/// MASTER_PORT a free port unless set) and waits for them. When one fails, the others get SIGTERM
/// (SIGKILL 10 s later). Returns 0 when every worker succeeded, else the exit status of the first
/// that failed (128 + signal when one was killed). Throws rdpn::Error for nproc < 1.
int run_local_workers(int nproc, const std::vector<std::string>& arguments);

}  // namespace rdpn::train
