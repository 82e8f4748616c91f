#pragma once
// Atomic file output: everything is written under a temporary name in the target's folder and
// renamed over the target when complete, so an interrupted run never leaves a partial file that
// looks complete. Temporary names start with ".tmp-" and end in the target's extension.
#include <filesystem>
#include <functional>
#include <string_view>

namespace rdpn {

/// The temporary path used for `target`: same folder, ".tmp-<pid>-<name>" (extension kept).
std::filesystem::path temporary_path_for(const std::filesystem::path& target);

/// Writes `bytes` to `target` atomically. Throws rdpn::Error naming the file on failure.
void write_file_atomic(const std::filesystem::path& target, std::string_view bytes);

/// Creates the temporary file exclusively (an entry already under its name, even a symbolic
/// link, is unlinked first, never followed), calls `write(temporary)` to fill it, then renames it
/// to `target`. On any exception the temporary file is removed and the exception rethrown.
void write_atomic_with(const std::filesystem::path& target,
                       const std::function<void(const std::filesystem::path&)>& write);

/// Creates `dir` (and parents); throws rdpn::Error naming it if it cannot be created or is not
/// writable.
void ensure_writable_directory(const std::filesystem::path& dir);

/// Reads a whole file; throws rdpn::Error naming it when missing or unreadable.
std::string read_file(const std::filesystem::path& file);

}  // namespace rdpn
