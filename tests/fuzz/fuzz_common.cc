#include "tests/fuzz/fuzz_common.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <system_error>

namespace rdpn::fuzz {
namespace fs = std::filesystem;

namespace {

fs::path make_scratch_dir() {
  const char* tmp = std::getenv("TMPDIR");
  fs::path dir = fs::path(tmp && *tmp ? tmp : "/tmp") /
                 ("rdpn-fuzz-" + std::to_string(static_cast<long>(getpid())));
  fs::create_directories(dir);
  return dir;
}

void remove_scratch_dir() {
  std::error_code ignored;
  fs::remove_all(scratch_dir(), ignored);
}

}  // namespace

const fs::path& scratch_dir() {
  static const fs::path dir = make_scratch_dir();
  // Registered after `dir` is constructed, so it runs before `dir` is destroyed.
  static const bool registered = std::atexit(remove_scratch_dir) == 0;
  (void)registered;
  return dir;
}

fs::path write_input(const std::string& name, const uint8_t* data, size_t size) {
  const fs::path file = scratch_dir() / name;
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write %s\n", file.c_str());
    std::abort();
  }
  return file;
}

fs::path write_text(const std::string& name, const std::string& text) {
  return write_input(name, reinterpret_cast<const uint8_t*>(text.data()), text.size());
}

}  // namespace rdpn::fuzz
