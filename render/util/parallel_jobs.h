#pragma once
// Independent jobs (scenes, images) on TBB's threads, without TBB's cancellation: when a task of
// a tbb::parallel_for throws, TBB cancels the loop's task group, and every parallel loop still
// running inside a sibling job returns early without an error, so that sibling finishes with
// partial results that look complete (a scene renamed complete without its frames' files).
#include <cstddef>
#include <functional>

namespace rdpn {

/// Runs job(i) for every i in [0, count), each as one task. A job that throws does not stop the
/// jobs already running (they finish whole); the jobs not started yet are skipped. Afterwards the
/// exception of the failed job with the lowest index is rethrown (the same whatever the threads).
void run_parallel_jobs(size_t count, const std::function<void(size_t)>& job);

}  // namespace rdpn
