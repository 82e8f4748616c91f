#pragma once
// Exclusive advisory locks (flock) between processes that write the same output: a lock file
// per unit of work (a scene), taken without waiting. The kernel releases the lock when the
// holder exits, killed or not, so a stale lock file never blocks a later run.
#include <filesystem>
#include <optional>
#include <string>

namespace rdpn {

class FileLock {
 public:
  /// Takes the lock of `file` (created when missing) or returns nothing when another holder,
  /// in this process or another, has it. Throws rdpn::Error naming the file when it cannot be
  /// created.
  /// The holder writes "process PID" into the file.
  static std::optional<FileLock> try_lock(const std::filesystem::path& file);
  /// Who holds the lock of `file`, as its holder wrote it ("another run" when unknown).
  static std::string holder(const std::filesystem::path& file);

  FileLock(FileLock&& other) noexcept;
  FileLock& operator=(FileLock&&) = delete;
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  /// Removes the lock file, then releases the lock.
  ~FileLock();

 private:
  FileLock(std::filesystem::path file, int fd) : file_(std::move(file)), fd_(fd) {}
  std::filesystem::path file_;
  int fd_ = -1;
};

}  // namespace rdpn
