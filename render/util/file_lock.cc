#include "render/util/file_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "render/util/error.h"

namespace rdpn {
namespace fs = std::filesystem;

std::optional<FileLock> FileLock::try_lock(const fs::path& file) {
  const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0666);
  if (fd < 0)
    throw_input_error(file.string(), "", "a lock file that can be created", std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    ::close(fd);
    if (error == EWOULDBLOCK) return std::nullopt;
    throw_input_error(file.string(), "", "a lock", std::strerror(error));
  }
  return FileLock(file, fd);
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
