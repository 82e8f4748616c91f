#include "render/io/codec/png_deflate.h"

#include <libdeflate.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include "render/io/codec/lz_deflate.h"
#include "render/util/error.h"

namespace rdpn {
namespace {

/// One row in PNG's byte order, filter type 1 (sub) first: out[0] = 1, then each byte minus the
/// byte `pixel_bytes` before it (0 before the row).
void filter_row(const uint8_t* in, int width, PngPixels layout, size_t pixel_bytes, uint8_t* out) {
  const size_t n = static_cast<size_t>(width) * pixel_bytes;
  thread_local std::vector<uint8_t> row;
  row.resize(n);
  if (layout == PngPixels::kBgr8) {
    for (size_t i = 0; i < n; i += 3) {
      row[i] = in[i + 2];
      row[i + 1] = in[i + 1];
      row[i + 2] = in[i];
    }
  } else if (layout == PngPixels::kGrey16) {
    for (size_t i = 0; i < n; i += 2) {
      uint16_t value;
      std::memcpy(&value, in + i, 2);
      row[i] = static_cast<uint8_t>(value >> 8);
      row[i + 1] = static_cast<uint8_t>(value & 0xFF);
    }
  } else {
    std::memcpy(row.data(), in, n);
  }
  out[0] = 1;
  for (size_t i = 0; i < n; ++i) {
    out[1 + i] = static_cast<uint8_t>(row[i] - (i >= pixel_bytes ? row[i - pixel_bytes] : 0));
  }
}

}  // namespace

void append_be32(std::string& out, uint32_t value) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<char>(value >> shift));
}

void append_png_chunk(std::string& png, const char* type, std::string_view data) {
  append_be32(png, static_cast<uint32_t>(data.size()));
  const size_t start = png.size();
  png.append(type, 4);
  png.append(data);
  append_be32(png, libdeflate_crc32(0, png.data() + start, png.size() - start));
}

std::string encode_png_deflate(const void* pixels, int width, int height, size_t row_bytes,
                               PngPixels layout, int level) {
  RDPN_CHECK(width > 0 && height > 0) << "PNG of " << width << " x " << height;
  const size_t pixel_bytes = layout == PngPixels::kBgr8 ? 3 : layout == PngPixels::kGrey16 ? 2 : 1;
  const size_t line = 1 + static_cast<size_t>(width) * pixel_bytes;
  thread_local std::vector<uint8_t> filtered, stream;
  filtered.resize(line * static_cast<size_t>(height));
  const auto* base = static_cast<const uint8_t*>(pixels);
  for (int v = 0; v < height; ++v) {
    filter_row(base + row_bytes * static_cast<size_t>(v), width, layout, pixel_bytes,
               filtered.data() + line * static_cast<size_t>(v));
  }
  lz_zlib_compress(filtered.data(), filtered.size(), level, stream);

  std::string png("\x89PNG\r\n\x1a\n", 8);
  std::string header;
  append_be32(header, static_cast<uint32_t>(width));
  append_be32(header, static_cast<uint32_t>(height));
  header.push_back(layout == PngPixels::kGrey16 ? 16 : 8);  // bit depth
  header.push_back(layout == PngPixels::kBgr8 ? 2 : 0);     // colour type: RGB or grey
  header.push_back(0);                                      // compression: deflate
  header.push_back(0);                                      // filter method 0
  header.push_back(0);                                      // no interlace
  append_png_chunk(png, "IHDR", header);
  append_png_chunk(png, "IDAT",
                   std::string_view(reinterpret_cast<const char*>(stream.data()), stream.size()));
  append_png_chunk(png, "IEND", "");
  return png;
}

}  // namespace rdpn
