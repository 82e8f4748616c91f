#pragma once
// A PNG writer for the images `scenes` writes besides the masks (rgb/ 8-bit BGR, depth/ 16-bit
// grey): every row "sub"-filtered (each byte minus the same channel's byte one pixel left), the
// filtered rows deflated as one zlib stream by libdeflate (lz_deflate.h). About twice as fast as
// OpenCV's libpng + zlib encoder on 640 x 480 frames (scripts/bench_labels.sh); any PNG decoder
// reads the files. The output is a pure function of the pixels (for one libdeflate version).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace rdpn {

/// The PNG container, shared by the project's PNG writers (this one and image_io.cc's runs-only
/// mask writer): `value` big-endian, and one chunk (length, type, data, CRC-32 of type + data).
void append_be32(std::string& out, uint32_t value);
void append_png_chunk(std::string& png, const char* type, std::string_view data);

/// How the pixels given to encode_png_deflate are laid out (host byte order).
enum class PngPixels {
  kGrey8,   // one byte per pixel
  kBgr8,    // three bytes, blue first (OpenCV's order); stored as PNG's RGB
  kGrey16,  // one uint16 per pixel; stored big-endian
};

/// The PNG file of a width x height image whose row v starts at pixels + v * row_bytes;
/// libdeflate at `level` (1 fastest .. 12 smallest).
std::string encode_png_deflate(const void* pixels, int width, int height, size_t row_bytes,
                               PngPixels layout, int level = 1);

}  // namespace rdpn
