// check_exr_attribute_sizes (exr_header_check.h): walks the attribute list of each header
// (name\0 type\0 int32 size, then size bytes; an empty name ends a header; multi-part files have
// one header per part and an empty one after the last).
#include "render/io/exr_header_check.h"

#include <cstdint>
#include <fstream>
#include <optional>
#include <string>

#include "render/util/error.h"

namespace rdpn {
namespace {

constexpr uint32_t kExrMagic = 20000630;
constexpr uint32_t kMultiPartFlag = 0x1000;
constexpr size_t kMaxNameLength = 256;  // OpenEXR's long names: 255 characters and the 0

/// The 0-terminated string at the stream's position; nullopt when there is none within
/// kMaxNameLength bytes or the stream ends.
std::optional<std::string> read_name(std::ifstream& in) {
  std::string text;
  for (size_t i = 0; i < kMaxNameLength; ++i) {
    const int c = in.get();
    if (c == std::char_traits<char>::eof()) return std::nullopt;
    if (c == 0) return text;
    text.push_back(static_cast<char>(c));
  }
  return std::nullopt;
}

template <typename T>
bool read_le(std::ifstream& in, T& value) {
  unsigned char bytes[sizeof(T)];
  if (!in.read(reinterpret_cast<char*>(bytes), sizeof(T))) return false;
  value = 0;
  for (size_t i = 0; i < sizeof(T); ++i) value |= static_cast<T>(bytes[i]) << (8 * i);
  return true;
}

}  // namespace

void check_exr_attribute_sizes(const std::filesystem::path& file) {
  std::error_code error;
  const uint64_t length = std::filesystem::file_size(file, error);
  if (error) return;
  std::ifstream in(file, std::ios::binary);
  uint32_t magic = 0, version = 0;
  if (!read_le(in, magic) || magic != kExrMagic || !read_le(in, version)) return;
  const bool multi_part = (version & kMultiPartFlag) != 0;
  for (bool first = true;; first = false) {
    if (!first) {
      // After a part's header: the empty header that ends the list, or the next part's.
      const int next = in.peek();
      if (next == 0 || next == std::char_traits<char>::eof()) return;
    }
    for (;;) {
      const std::optional<std::string> name = read_name(in);
      if (!name) return;
      if (name->empty()) break;
      const std::optional<std::string> type = read_name(in);
      int32_t size = 0;
      if (!type || !read_le(in, size)) return;
      const uint64_t at = static_cast<uint64_t>(in.tellg());
      const uint64_t rest = length > at ? length - at : 0;
      if (size < 0 || static_cast<uint64_t>(size) > rest) {
        throw_input_error(
            file.string(), "header attribute \"" + *name + "\" (" + *type + ")",
            "a size of at most " + std::to_string(rest) + " bytes (what the file holds after it)",
            std::to_string(size) + " bytes");
      }
      in.seekg(size, std::ios::cur);
    }
    if (!multi_part) return;
  }
}

}  // namespace rdpn
