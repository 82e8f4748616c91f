#pragma once
// The project's one progress bar: rate and ETA on a terminal (stderr), plain log lines otherwise
// (one per 10 % and at the end), with an optional status text (a loss, a throughput). Used by
// rdpn-render's jobs and rdpn-train's fit and eval. Thread-safe: advance() may be called from
// worker threads.
#include <unistd.h>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>

namespace rdpn {

class Progress {
 public:
  /// `already_done` of `total` were done before (a resumed run): the rate and ETA count from there.
  Progress(std::string label, long total, std::string unit = "items", long already_done = 0)
      : label_(std::move(label)),
        unit_(std::move(unit)),
        total_(total),
        done_(already_done),
        first_(already_done),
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

  /// Text shown after the rate from the next line on (e.g. "loss 0.4210").
  void set_status(std::string status) {
    std::lock_guard<std::mutex> lock(mutex_);
    status_ = std::move(status);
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
    const double rate = seconds > 0 ? (done_ - first_) / seconds : 0.0;
    const double eta = rate > 0 ? (total_ - done_) / rate : 0.0;
    const int percent = total_ > 0 ? static_cast<int>(100 * done_ / total_) : 100;
    if (terminal_) {
      const int width = 30;
      const int filled = total_ > 0 ? static_cast<int>(width * done_ / total_) : width;
      std::string bar(filled, '#');
      bar.resize(width, '.');
      std::fprintf(stderr, "\r%s [%s] %ld/%ld %s, %.2f/s%s, ETA %.0f s   %s", label_.c_str(),
                   bar.c_str(), done_, total_, unit_.c_str(), rate, status_text().c_str(), eta,
                   final_line ? "\n" : "");
      std::fflush(stderr);
    } else if (final_line || percent / 10 > last_decile_) {
      last_decile_ = percent / 10;
      std::fprintf(stderr, "%s: %ld/%ld %s (%d %%), %.2f/s%s, %.1f s elapsed, ETA %.0f s\n",
                   label_.c_str(), done_, total_, unit_.c_str(), percent, rate,
                   status_text().c_str(), seconds, eta);
    }
  }
  std::string status_text() const { return status_.empty() ? "" : ", " + status_; }

  std::string label_, unit_, status_;
  long total_;
  long done_ = 0, first_ = 0;
  bool terminal_;
  bool finished_ = false;
  int last_decile_ = -1;
  Clock::time_point start_;
  std::mutex mutex_;
};

}  // namespace rdpn
