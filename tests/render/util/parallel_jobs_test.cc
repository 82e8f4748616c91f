// run_parallel_jobs: a job that fails does not cut short the parallel loops of the jobs running
// beside it (TBB's cancellation would, silently), and the first failure by index is rethrown.
#include "render/util/parallel_jobs.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>

namespace rdpn {
namespace {

/// Job 0 throws once job 1 is inside its nested loop; job 1 counts the items its nested loop
/// completes. `run` is the way the two jobs are run.
template <typename Run>
int items_done_beside_a_failure(Run run) {
  std::atomic<bool> nested_started{false};
  std::atomic<int> done{0};
  try {
    run(2, [&](size_t job) {
      if (job == 0) {
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
        while (!nested_started && std::chrono::steady_clock::now() < deadline)
          std::this_thread::yield();
        throw std::runtime_error("job 0 failed");
      }
      tbb::parallel_for(0, 2000, [&](int) {
        nested_started = true;
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        ++done;
      });
    });
  } catch (const std::runtime_error&) {
  }
  return done;
}

TEST(ParallelJobs, AFailedJobDoesNotCutShortTheLoopsOfTheJobsBesideIt) {
  tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
  const int with_jobs = items_done_beside_a_failure(
      [](size_t n, const std::function<void(size_t)>& job) { run_parallel_jobs(n, job); });
  const int with_tbb =
      items_done_beside_a_failure([](size_t n, const std::function<void(size_t)>& job) {
        tbb::parallel_for(size_t{0}, n, job, tbb::simple_partitioner());
      });
  std::printf(
      "nested items done beside a failed job: %d of 2000 (run_parallel_jobs), %d of 2000 "
      "(tbb::parallel_for, whose cancellation stops them silently)\n",
      with_jobs, with_tbb);
  EXPECT_EQ(with_jobs, 2000);
}

TEST(ParallelJobs, TheFailureOfTheLowestIndexIsRethrownAndLaterJobsAreSkipped) {
  tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
  // Jobs 0 and 1 both fail, once both run: the rethrown failure is job 0's whichever finishes
  // first.
  std::atomic<int> started{0};
  try {
    run_parallel_jobs(2, [&](size_t i) {
      ++started;
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
      while (started < 2 && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
      if (i == 1) throw std::runtime_error("job 1");
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      throw std::runtime_error("job 0");
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "job 0");
  }
  // One failure among many: the jobs not started by then are skipped.
  std::atomic<int> ran{0};
  EXPECT_THROW(run_parallel_jobs(200,
                                 [&](size_t i) {
                                   ++ran;
                                   if (i == 0) throw std::runtime_error("job 0");
                                   std::this_thread::sleep_for(std::chrono::milliseconds(1));
                                 }),
               std::runtime_error);
  EXPECT_LT(ran.load(), 200) << "the jobs after the failure were skipped";
  // No failure: every job runs once.
  std::atomic<int> all{0};
  run_parallel_jobs(50, [&](size_t) { ++all; });
  EXPECT_EQ(all.load(), 50);
}

}  // namespace
}  // namespace rdpn
