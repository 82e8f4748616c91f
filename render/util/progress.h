#pragma once
// A progress bar with rate and ETA on a terminal (stderr), plain log lines otherwise (one per
// 10 % and at the end). Thread-safe: advance() may be called from worker threads.
#include <unistd.h>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>

namespace rdpn {

class Progress {
 public:
  Progress(std::string label, long total, std::string unit = "items")
      : label_(std::move(label)),
        unit_(std::move(unit)),
        total_(total),
        terminal_(::isatty(::fileno(stderr)) != 0),
        start_(Clock::now()) {}
  ~Progress() { finish(); }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void advance(long count = 1) {
    std::lock_guard<std::mutex> lock(mutex_);
    done_ += count;
    print(false);
  }

  void finish() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return;
    finished_ = true;
    print(true);
  }

 private:
  using Clock = std::chrono::steady_clock;

  void print(bool final_line) {
    const double seconds = std::chrono::duration<double>(Clock::now() - start_).count();
    const double rate = seconds > 0 ? done_ / seconds : 0.0;
    const double eta = rate > 0 ? (total_ - done_) / rate : 0.0;
    const int percent = total_ > 0 ? static_cast<int>(100 * done_ / total_) : 100;
    if (terminal_) {
      const int width = 30;
      const int filled = total_ > 0 ? static_cast<int>(width * done_ / total_) : width;
      std::string bar(filled, '#');
      bar.resize(width, '.');
      std::fprintf(stderr, "\r%s [%s] %ld/%ld %s, %.2f/s, ETA %.0f s   %s", label_.c_str(),
                   bar.c_str(), done_, total_, unit_.c_str(), rate, eta, final_line ? "\n" : "");
      std::fflush(stderr);
    } else if (final_line || percent / 10 > last_decile_) {
      last_decile_ = percent / 10;
      std::fprintf(stderr, "%s: %ld/%ld %s (%d %%), %.2f/s, %.1f s elapsed, ETA %.0f s\n",
                   label_.c_str(), done_, total_, unit_.c_str(), percent, rate, seconds, eta);
    }
  }

  std::string label_, unit_;
  long total_;
  long done_ = 0;
  bool terminal_;
  bool finished_ = false;
  int last_decile_ = -1;
  Clock::time_point start_;
  std::mutex mutex_;
};

}  // namespace rdpn
