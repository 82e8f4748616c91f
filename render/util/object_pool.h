#pragma once
// Objects handed out for reuse (per-image working buffers of parallel loops): pools rather than
// thread-locals, because TBB may start another item on a thread that waits inside a nested loop.
#include <memory>
#include <mutex>
#include <vector>

namespace rdpn {

/// take() gives a free object (or a new, default-constructed one), give() returns it for a later
/// take(). Thread-safe.
template <typename T>
class ObjectPool {
 public:
  std::unique_ptr<T> take() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (free_.empty()) return std::make_unique<T>();
    std::unique_ptr<T> object = std::move(free_.back());
    free_.pop_back();
    return object;
  }
  void give(std::unique_ptr<T> object) {
    std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(std::move(object));
  }

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<T>> free_;
};

}  // namespace rdpn
