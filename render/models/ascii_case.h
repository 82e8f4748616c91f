#pragma once
// Internal to render/models: ASCII case folding for file extensions and PLY keywords.
#include <cctype>
#include <string>

namespace rdpn {

/// `text` with the ASCII letters A-Z made lower case (other bytes unchanged).
inline std::string lowercase_ascii(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

}  // namespace rdpn
