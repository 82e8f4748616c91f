#pragma once
// What the benchmark binaries share: the median of repeated timings and the process's CPU time.
#include <sys/resource.h>

#include <algorithm>
#include <vector>

namespace rdpn::bench {

/// The median of `values` (the upper one of an even count); values must not be empty.
inline double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

/// CPU seconds of this process (all threads, user + system): on a shared machine wall time
/// measures the others' load too; CPU time / threads is what a run would take on idle cores.
inline double cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
         1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

}  // namespace rdpn::bench
