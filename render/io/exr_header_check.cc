// check_exr_attribute_sizes (exr_header_check.h): walks the attribute list of each header
// (name\0 type\0 int32 size, then size bytes; an empty name ends a header; multi-part files have
// one header per part and an empty one after the last).
#include "render/io/exr_header_check.h"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <iomanip>
#include <map>
#include <optional>
#include <sstream>
#include <string>

#include "render/util/error.h"
#include "render/util/little_endian.h"

namespace rdpn {
namespace {

constexpr uint32_t kExrMagic = 20000630;
constexpr uint32_t kMultiPartFlag = 0x1000;
constexpr uint32_t kLongNamesFlag = 0x400;
// The longest name the format allows: 31 characters without the long-names flag, 255 with it.
// OpenEXR 3.1 reads longer names without the flag too (a 40-character one reads); the walk
// refuses a name longer than the version allows, so that it never ends a name where OpenEXR
// does not.
constexpr size_t kShortNameLength = 31, kLongNameLength = 255;

/// The 0-terminated string at the stream's position. nullopt when the stream ends first;
/// `too_long` is set (and nullopt returned) when no 0 comes within `max_length` + 1 bytes.
std::optional<std::string> read_name(std::ifstream& in, size_t max_length, bool& too_long) {
  std::string text;
  too_long = false;
  for (size_t i = 0; i <= max_length; ++i) {
    const int c = in.get();
    if (c == std::char_traits<char>::eof()) return std::nullopt;
    if (c == 0) return text;
    text.push_back(static_cast<char>(c));
  }
  too_long = true;
  return std::nullopt;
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

/// The bytes OpenEXR 3.1 reads for a value of `type` whatever size the header declares (its
/// typed readers read their type's fields); nullopt for the types it reads by the declared size
/// (string, floatvector, idmanifest, and an unknown type: opaque) or by their content (chlist,
/// stringvector, preview: `content_problem`).
std::optional<int32_t> fixed_size_of(const std::string& type) {
  static const std::map<std::string, int32_t> sizes = {{"box2i", 16},
                                                       {"box2f", 16},
                                                       {"chromaticities", 32},
                                                       {"compression", 1},
                                                       {"deepImageState", 1},
                                                       {"double", 8},
                                                       {"envmap", 1},
                                                       {"float", 4},
                                                       {"int", 4},
                                                       {"keycode", 28},
                                                       {"lineOrder", 1},
                                                       {"m33f", 36},
                                                       {"m33d", 72},
                                                       {"m44f", 64},
                                                       {"m44d", 128},
                                                       {"rational", 8},
                                                       {"tiledesc", 9},
                                                       {"timecode", 8},
                                                       {"v2i", 8},
                                                       {"v2f", 8},
                                                       {"v2d", 16},
                                                       {"v3i", 12},
                                                       {"v3f", 12},
                                                       {"v3d", 24}};
  const auto found = sizes.find(type);
  if (found == sizes.end()) return std::nullopt;
  return found->second;
}

/// The types whose length OpenEXR 3.1 takes from their content: the walk reads their values.
bool framed_by_content(const std::string& type) {
  return type == "chlist" || type == "stringvector" || type == "preview";
}

/// What the value of an attribute must be and what it is, where OpenEXR 3.1 would read it to a
/// length other than its declared `value.size()` (or the declared size is no whole number of
/// floats); nullopt when the two agree.
struct FramingProblem {
  std::string expected, found;
};
std::optional<FramingProblem> content_problem(const std::string& type, const std::string& value,
                                              size_t max_name_length) {
  const size_t size = value.size();
  if (type == "chlist") {
    // Channels: name\0, pixel type, pLinear, 3 reserved bytes, x and y sampling (16 bytes);
    // an empty name ends the list.
    for (size_t at = 0;;) {
      const size_t end = value.find('\0', at);
      if (end == std::string::npos || end - at > max_name_length) {
        return FramingProblem{"channel names of at most " + std::to_string(max_name_length) +
                                  " characters and an empty name within its " +
                                  std::to_string(size) + " bytes",
                              "none from byte " + std::to_string(at)};
      }
      if (end == at) {
        if (end + 1 == size) return std::nullopt;
        return FramingProblem{
            "a channel list that ends at its size (" + std::to_string(size) + " bytes)",
            "one that ends after " + std::to_string(end + 1) + " bytes"};
      }
      if (end + 17 > size) {
        return FramingProblem{"16 bytes after channel \"" + value.substr(at, end - at) +
                                  "\" within its " + std::to_string(size) + " bytes",
                              std::to_string(size - end - 1) + " bytes"};
      }
      at = end + 17;
    }
  }
  if (type == "stringvector") {
    // Strings, each after its int32 length, to the declared size exactly.
    for (size_t at = 0; at < size;) {
      const int64_t length = at + 4 <= size ? le32(value, at) : -1;
      if (length < 0 || static_cast<uint64_t>(length) > size - at - 4) {
        return FramingProblem{
            "strings each after a length that fits the " + std::to_string(size) + " bytes",
            at + 4 <= size
                ? "a length of " + std::to_string(length) + " at byte " + std::to_string(at)
                : std::to_string(size - at) + " bytes left over"};
      }
      at += 4 + static_cast<size_t>(length);
    }
    return std::nullopt;
  }
  if (type == "preview") {
    // Width, height (uint32), then 4 bytes per pixel.
    const uint64_t width = size >= 8 ? static_cast<uint32_t>(le32(value, 0)) : 0;
    const uint64_t height = size >= 8 ? static_cast<uint32_t>(le32(value, 4)) : 0;
    if (size >= 8 && (size - 8) % 4 == 0 && (size - 8) / 4 == width * height) return std::nullopt;
    return FramingProblem{"8 + 4 x width x height bytes",
                          size >= 8 ? std::to_string(size) + " bytes for " + std::to_string(width) +
                                          " x " + std::to_string(height)
                                    : std::to_string(size) + " bytes"};
  }
  return std::nullopt;
}

/// Throws when OpenEXR 3.1 would read the attribute `name` of `type` to a length other than the
/// `size` the header declares: it would then read every later attribute out of step, its name,
/// type and size from other bytes than this walk did (a size of up to 2 GB taken from the
/// bytes of a name, allocated before the file is found short). `value`: its bytes where
/// framed_by_content(type), else empty.
void check_attribute_framing(const std::filesystem::path& file, const std::string& name,
                             const std::string& type, int32_t size, const std::string& value,
                             size_t max_name_length) {
  const std::string field = "header attribute \"" + name + "\" (" + type + ")";
  if (const std::optional<int32_t> fixed = fixed_size_of(type); fixed && *fixed != size) {
    throw_input_error(file.string(), field,
                      "a size of " + std::to_string(*fixed) + " bytes (a " + type + ")",
                      std::to_string(size) + " bytes");
  }
  if (type == "floatvector" && size % 4 != 0) {
    throw_input_error(file.string(), field, "a size that is a whole number of floats (4 bytes)",
                      std::to_string(size) + " bytes");
  }
  if (framed_by_content(type)) {
    if (const auto problem = content_problem(type, value, max_name_length)) {
      throw_input_error(file.string(), field, problem->expected, problem->found);
    }
  }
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
  if (!read_little_endian(in, magic) || magic != kExrMagic || !read_little_endian(in, version))
    return;
  const bool multi_part = (version & kMultiPartFlag) != 0;
  const size_t max_name_length =
      (version & kLongNamesFlag) != 0 ? kLongNameLength : kShortNameLength;
  // A name (attribute or type) at the stream's position; nullopt at the end of the file, which
  // OpenEXR reports; too long a name is refused (OpenEXR would read on out of step).
  const auto next_name = [&](const char* what) -> std::optional<std::string> {
    const uint64_t at = static_cast<uint64_t>(in.tellg());
    bool too_long = false;
    std::optional<std::string> name = read_name(in, max_name_length, too_long);
    if (too_long) {
      throw_input_error(
          file.string(), std::string("header ") + what + " at byte " + std::to_string(at),
          "a name of at most " + std::to_string(max_name_length) + " characters ended by a 0" +
              (max_name_length == kShortNameLength ? " (no long-names flag)" : ""),
          "no 0 within " + std::to_string(max_name_length + 1) + " bytes");
    }
    return name;
  };
  for (bool first = true;; first = false) {
    if (!first) {
      // After a part's header: the empty header that ends the list, or the next part's.
      const int next = in.peek();
      if (next == 0 || next == std::char_traits<char>::eof()) return;
    }
    PixelClaim claim;
    for (;;) {
      const std::optional<std::string> name = next_name("attribute name");
      if (!name) return;
      if (name->empty()) break;
      const std::optional<std::string> type = next_name("attribute type");
      int32_t size = 0;
      if (!type || !read_little_endian(in, size)) return;
      const uint64_t at = static_cast<uint64_t>(in.tellg());
      const uint64_t rest = length > at ? length - at : 0;
      if (size < 0 || static_cast<uint64_t>(size) > rest) {
        throw_input_error(
            file.string(), "header attribute \"" + *name + "\" (" + *type + ")",
            "a size of at most " + std::to_string(rest) + " bytes (what the file holds after it)",
            std::to_string(size) + " bytes");
      }
      const bool noted = *name == "dataWindow" || *name == "channels" || *name == "compression";
      std::string value;
      if (noted || framed_by_content(*type)) {
        value.resize(static_cast<size_t>(size));
        if (!in.read(value.data(), size)) return;
      } else {
        in.seekg(size, std::ios::cur);
      }
      check_attribute_framing(file, *name, *type, size, value, max_name_length);
      if (noted) note_attribute(*name, *type, value, claim);
    }
    check_pixel_claim(file, length, claim);
    if (!multi_part) return;
  }
}

}  // namespace rdpn
