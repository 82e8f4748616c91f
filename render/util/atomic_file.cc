#include "render/util/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "render/util/error.h"

namespace rdpn {
namespace fs = std::filesystem;

fs::path temporary_path_for(const fs::path& target) {
  const std::string name = ".tmp-" + std::to_string(::getpid()) + "-" + target.filename().string();
  return target.parent_path() / name;
}

namespace {

// Makes `temporary` a new empty regular file of ours and returns it open for writing (the caller
// closes it): whatever stands under that name (a file a killed process of the same pid left, or a
// link planted in a shared folder) is unlinked, never followed, and the file is created
// exclusively.
int create_exclusively(const fs::path& temporary, const fs::path& target) {
  if (::unlink(temporary.c_str()) != 0 && errno != ENOENT) {
    throw_input_error(target.string(), "", "a writable folder", std::strerror(errno));
  }
  const int fd =
      ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
  if (fd < 0) throw_input_error(target.string(), "", "a writable file", std::strerror(errno));
  return fd;
}

// Runs `write(temporary)`, which must leave `target`'s temporary file complete and closed, then
// renames it over `target`; on any error the temporary file is removed and the error rethrown.
template <typename Write>
void commit_through_temporary(const fs::path& target, Write&& write) {
  const fs::path temporary = temporary_path_for(target);
  try {
    write(temporary);
    std::error_code error;
    fs::rename(temporary, target, error);
    if (error) throw_input_error(target.string(), "", "a writable file", error.message());
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
}

}  // namespace

void write_atomic_with(const fs::path& target, const std::function<void(const fs::path&)>& write) {
  commit_through_temporary(target, [&](const fs::path& temporary) {
    ::close(create_exclusively(temporary, target));
    write(temporary);
  });
}

void write_file_atomic(const fs::path& target, std::string_view bytes) {
  // POSIX calls rather than a std::ofstream: no stream buffer, one write for the bytes (most
  // files of a dataset are a few KB, where the stream's setup is a good part of the cost). The
  // bytes go through the descriptor that created the file: opening it again with O_TRUNC made
  // ext4 (its auto_da_alloc for a truncated file) start the file's writeback in close().
  commit_through_temporary(target, [&](const fs::path& temporary) {
    const int fd = create_exclusively(temporary, target);
    size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t written = ::write(fd, bytes.data() + done, bytes.size() - done);
      if (written < 0 && errno == EINTR) continue;
      if (written <= 0) {
        const std::string reason = written < 0 ? std::strerror(errno) : "a write error";
        ::close(fd);
        throw_input_error(target.string(), "", "all bytes written", reason);
      }
      done += static_cast<size_t>(written);
    }
    if (::close(fd) != 0) {
      throw_input_error(target.string(), "", "all bytes written", std::strerror(errno));
    }
  });
}

void ensure_writable_directory(const fs::path& dir) {
  std::error_code error;
  fs::create_directories(dir, error);
  if (error || !fs::is_directory(dir)) {
    throw_input_error(dir.string(), "", "a folder that can be created",
                      error ? error.message() : "not a folder");
  }
  if (::access(dir.c_str(), W_OK) != 0) {
    throw_input_error(dir.string(), "", "a writable folder", std::strerror(errno));
  }
}

std::string read_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw_input_error(file.string(), "", "a readable file",
                      fs::exists(file) ? std::strerror(errno) : "no such file");
  }
  std::ostringstream content;
  content << in.rdbuf();
  return content.str();
}

}  // namespace rdpn
