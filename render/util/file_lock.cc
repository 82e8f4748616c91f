#include "render/util/file_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <string>

#include "render/util/error.h"

namespace rdpn {
namespace fs = std::filesystem;

std::optional<FileLock> FileLock::try_lock(const fs::path& file) {
  for (;;) {
    const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd < 0) {
      throw_input_error(file.string(), "", "a lock file that can be created", std::strerror(errno));
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int error = errno;
      ::close(fd);
      if (error == EWOULDBLOCK) return std::nullopt;
      throw_input_error(file.string(), "", "a lock", std::strerror(error));
    }
    // The holder before us may have removed the file between our open and our lock: then we
    // hold a file nobody else will open, and must lock the one at the path now.
    struct stat held {
    }, named{};
    if (::fstat(fd, &held) == 0 && ::stat(file.c_str(), &named) == 0 &&
        held.st_dev == named.st_dev && held.st_ino == named.st_ino) {
      // Who holds it, for the message of a run that finds it taken.
      const std::string holder = "process " + std::to_string(::getpid()) + "\n";
      if (::ftruncate(fd, 0) == 0 && ::write(fd, holder.data(), holder.size()) < 0) {
        // The note is a courtesy; the lock holds without it.
      }
      return FileLock(file, fd);
    }
    ::close(fd);
  }
}

std::string FileLock::holder(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  return line.empty() ? "another run" : line;
}

FileLock::FileLock(FileLock&& other) noexcept : file_(std::move(other.file_)), fd_(other.fd_) {
  other.fd_ = -1;
}

FileLock::~FileLock() {
  if (fd_ < 0) return;
  ::unlink(file_.c_str());  // while held: a waiting run then locks a file nobody else has
  ::close(fd_);
}

}  // namespace rdpn
