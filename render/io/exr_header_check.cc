// check_exr_attribute_sizes (exr_header_check.h): walks the attribute list of each header
// (name\0 type\0 int32 size, then size bytes; an empty name ends a header; multi-part files have
// one header per part and an empty one after the last).
#include "render/io/exr_header_check.h"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <iomanip>
#include <optional>
#include <sstream>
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

/// What a header says of its pixels: the data window and the channels' bytes per pixel.
struct PixelClaim {
  bool has_window = false, has_channels = false, checkable_compression = false;
  int64_t width = 0, height = 0;
  double bytes_per_pixel = 0;
};

int32_t le32(const std::string& bytes, size_t at) {
  uint32_t value = 0;
  for (size_t i = 0; i < 4; ++i)
    value |= static_cast<uint32_t>(static_cast<uint8_t>(bytes[at + i])) << (8 * i);
  return static_cast<int32_t>(value);
}

/// Reads the attributes whose values bound the pixel data (dataWindow, channels, compression).
void note_attribute(const std::string& name, const std::string& type, const std::string& value,
                    PixelClaim& claim) {
  if (name == "dataWindow" && type == "box2i" && value.size() == 16) {
    claim.width = static_cast<int64_t>(le32(value, 8)) - le32(value, 0) + 1;
    claim.height = static_cast<int64_t>(le32(value, 12)) - le32(value, 4) + 1;
    claim.has_window = true;
  } else if (name == "compression" && type == "compression" && value.size() == 1) {
    // NONE, RLE, ZIPS, ZIP: none expands its data more than deflate's 1032:1.
    claim.checkable_compression = static_cast<uint8_t>(value[0]) <= 3;
  } else if (name == "channels" && type == "chlist") {
    double bytes = 0;
    size_t at = 0;
    while (at < value.size() && value[at] != 0) {
      const size_t end = value.find('\0', at);
      if (end == std::string::npos || end + 17 > value.size()) return;
      const int32_t pixel_type = le32(value, end + 1);
      const int64_t x_sampling = le32(value, end + 9), y_sampling = le32(value, end + 13);
      const double size = pixel_type == 1 ? 2.0 : 4.0;  // HALF; UINT, FLOAT
      if (x_sampling > 0 && y_sampling > 0)
        bytes += size / static_cast<double>(x_sampling * y_sampling);
      at = end + 17;
    }
    claim.bytes_per_pixel = bytes;
    claim.has_channels = true;
  }
}

/// Throws when the pixels `claim` describes could not come from `length` bytes.
void check_pixel_claim(const std::filesystem::path& file, uint64_t length,
                       const PixelClaim& claim) {
  if (!claim.has_window || !claim.has_channels || !claim.checkable_compression) return;
  if (claim.width <= 0 || claim.height <= 0) return;  // OpenEXR reports those
  constexpr double kMaxExpansion = 1032;              // deflate's largest ratio
  const double pixels = static_cast<double>(claim.width) * static_cast<double>(claim.height);
  const double most = kMaxExpansion * static_cast<double>(length);
  if (pixels * claim.bytes_per_pixel <= most) return;
  const double at_most = claim.bytes_per_pixel > 0 ? std::floor(most / claim.bytes_per_pixel) : 0;
  std::ostringstream expected;
  expected << "at most " << static_cast<int64_t>(at_most) << " pixels of " << std::setprecision(4)
           << claim.bytes_per_pixel << " bytes for a file of " << length
           << " bytes (ZIP expands at most 1032:1)";
  throw_input_error(file.string(), "dataWindow", expected.str(),
                    std::to_string(claim.width) + " x " + std::to_string(claim.height));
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
    PixelClaim claim;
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
      if (*name == "dataWindow" || *name == "channels" || *name == "compression") {
        std::string value(static_cast<size_t>(size), '\0');
        if (!in.read(value.data(), size)) return;
        note_attribute(*name, *type, value, claim);
      } else {
        in.seekg(size, std::ios::cur);
      }
    }
    check_pixel_claim(file, length, claim);
    if (!multi_part) return;
  }
}

}  // namespace rdpn
