#pragma once
// A decoder for the PNG files that BOP depth and mask images are: grayscale (colour type 0), 8 or
// 16 bits per sample, not interlaced, every filter type (None, Sub, Up, Average, Paeth). The
// IDAT stream is inflated with libdeflate in one call, several times faster than libpng + zlib.
//
// It takes only files that libpng (through OpenCV's imdecode(IMREAD_UNCHANGED)) decodes to the
// same samples: critical chunks IHDR (first), consecutive IDATs and IEND with valid CRCs, no
// PLTE or tRNS, an IDAT zlib stream that inflates to exactly the image (valid Adler-32, nothing
// after it), filter bytes 0..4, width and height 1..kGrayPngMaxSide. Ancillary chunks other than
// tRNS are skipped unread, as libpng does for these images. Everything else is left to the
// caller (image_io.cc falls back to OpenCV, which also reports corrupt files).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace rdpn {

/// The largest width or height decode_gray_png takes (larger images go to OpenCV).
constexpr int kGrayPngMaxSide = 1 << 15;

/// A decoded grayscale PNG: `height` rows of `width` samples of `bit_depth` (8 or 16) bits as
/// stored in the file (16-bit samples big-endian), unfiltered. Row v starts at
/// buffer[v * stride + 1] (each row keeps the byte in front that held its filter type).
struct GrayPng {
  int width = 0, height = 0;
  int bit_depth = 0;            // 8 or 16
  size_t stride = 0;            // 1 + width * bit_depth / 8
  std::vector<uint8_t> buffer;  // height * stride bytes; reused by the next decode

  const uint8_t* row(int v) const { return buffer.data() + static_cast<size_t>(v) * stride + 1; }
  /// Sample u of row v (0..255 or 0..65535).
  uint16_t sample(int v, int u) const {
    const uint8_t* r = row(v);
    return bit_depth == 8 ? r[u] : static_cast<uint16_t>((r[2 * u] << 8) | r[2 * u + 1]);
  }
};

/// Decodes the PNG file data[0, size) into `png` (reusing its buffer) and returns true when it is
/// a file this decoder takes (see above). Returns false otherwise, `png` then unspecified; when
/// the file is of the kind taken but damaged (bad CRC, truncated, bad zlib stream or filter
/// byte), `problem` (if given) says what was found, else it is left empty. Thread-safe; throws
/// only std::bad_alloc.
bool decode_gray_png(const uint8_t* data, size_t size, GrayPng& png,
                     std::string* problem = nullptr);

}  // namespace rdpn
