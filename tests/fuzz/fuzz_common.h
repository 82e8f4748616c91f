#pragma once
// Shared by the libFuzzer targets of tests/fuzz (README.md there).
//
// The contract every target checks: a reader given arbitrary bytes either returns or throws
// rdpn::Error (the project's error for bad input, render/util/error.h). Anything else is a bug
// the fuzzer reports: a crash, a sanitizer report, a leak, an rdpn::InternalError (a failed
// RDPN_CHECK: never input validation) or any other exception escaping (libFuzzer reports the
// uncaught exception as a deadly signal).
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace rdpn::fuzz {

/// A scratch folder of this process (created on first use, removed at exit): the same folder on
/// every call, so a target reuses its files from one input to the next.
const std::filesystem::path& scratch_dir();

/// Writes data[0, size) to scratch_dir() / name (replacing it) and returns that path.
std::filesystem::path write_input(const std::string& name, const uint8_t* data, size_t size);

/// Writes `text` to scratch_dir() / name (replacing it) and returns that path.
std::filesystem::path write_text(const std::string& name, const std::string& text);

/// Runs `read` and swallows rdpn::Error only (the expected outcome for bad input); every other
/// exception propagates to libFuzzer.
template <typename Read>
void expect_ok_or_error(Read&& read);

}  // namespace rdpn::fuzz

#include "render/util/error.h"

template <typename Read>
void rdpn::fuzz::expect_ok_or_error(Read&& read) {
  try {
    read();
  } catch (const rdpn::Error&) {
    // Bad input, reported as the project promises.
  }
}
