#pragma once
// LibTorch's CPU kernels run on OpenMP (libgomp), whose idle threads spin by default. On a shared
// machine (another process on the same cores) a spinning thread takes the core its partner needs,
// and every parallel region waits for a descheduled thread: measured here, one cpu-preset
// forward pass took 1.5 s with 2 threads beside a renderer, 0.07 s with OMP_WAIT_POLICY=PASSIVE.
// libgomp reads the variable when it is loaded, before main(), so the binaries re-execute
// themselves once with it set. A user's own OMP_WAIT_POLICY (e.g. ACTIVE) is kept.
#include <unistd.h>
#include <cstdlib>

namespace rdpn::train {

/// Call first thing in main(): when OMP_WAIT_POLICY is unset, sets it to PASSIVE and re-executes
/// /proc/self/exe with the same arguments (returns only when that is impossible).
inline void ensure_passive_omp_wait(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  ::setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  ::execv("/proc/self/exe", argv);
}

}  // namespace rdpn::train
