#pragma once
// Names that become one folder inside an output folder (split names): they must not climb out
// of it or name another place.
#include <algorithm>
#include <cctype>
#include <string>

namespace rdpn {

/// True for a non-empty name of letters, digits, '_', '-' and '.', not starting with '.'
/// (so never "..", an absolute path or a path with separators).
inline bool is_plain_folder_name(const std::string& name) {
  return !name.empty() && name[0] != '.' && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  });
}

}  // namespace rdpn
