#include "render/util/parallel_jobs.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <exception>
#include <vector>

namespace rdpn {

void run_parallel_jobs(size_t count, const std::function<void(size_t)>& job) {
  std::vector<std::exception_ptr> errors(count);
  std::atomic<bool> failed{false};
  tbb::parallel_for(
      size_t{0}, count,
      [&](size_t i) {
        if (failed.load()) return;
        try {
          job(i);
        } catch (...) {
          errors[i] = std::current_exception();
          failed.store(true);
        }
      },
      tbb::simple_partitioner());
  for (const std::exception_ptr& error : errors) {
    if (error) std::rethrow_exception(error);
  }
}

}  // namespace rdpn
