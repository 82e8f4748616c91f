#include "render/io/codec/png_gray.h"

#include <libdeflate.h>

#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>

namespace rdpn {
namespace {

constexpr uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

uint32_t read_be32(const uint8_t* p) {
  return (static_cast<uint32_t>(p[0]) << 24) | (static_cast<uint32_t>(p[1]) << 16) |
         (static_cast<uint32_t>(p[2]) << 8) | p[3];
}

/// One chunk of the file: its 4-letter type, data[0, length) and whether its CRC matches.
struct Chunk {
  char type[5] = {};
  const uint8_t* data = nullptr;
  uint32_t length = 0;
  size_t offset = 0;  // of the chunk's length field in the file

  bool is(const char* name) const { return std::memcmp(type, name, 4) == 0; }
  bool critical() const { return (type[0] & 0x20) == 0; }
  bool crc_ok() const {
    const uint32_t crc = static_cast<uint32_t>(libdeflate_crc32(0, data - 4, length + 4));
    return crc == read_be32(data + length);
  }
};

/// Reads the chunk at `offset`; false when the file ends inside it (`problem` says so) or its
/// type is not 4 ASCII letters.
bool read_chunk(const uint8_t* file, size_t size, size_t offset, Chunk& chunk,
                std::string* problem) {
  if (size - offset < 12) {
    if (problem)
      *problem =
          "truncated: the file ends at byte " + std::to_string(size) + " inside a chunk header";
    return false;
  }
  chunk.length = read_be32(file + offset);
  chunk.offset = offset;
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>(file[offset + 4 + i]);
    if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'))) return false;
    chunk.type[i] = c;
  }
  if (chunk.length > 0x7fffffffu || chunk.length > size - offset - 12) {
    if (problem) {
      *problem = std::string("truncated: chunk ") + chunk.type + " at byte " +
                 std::to_string(offset) + " has " + std::to_string(chunk.length) +
                 " data bytes, the file ends before";
    }
    return false;
  }
  chunk.data = file + offset + 8;
  return true;
}

/// The IHDR fields this decoder takes; false for any other image.
bool read_header(const Chunk& ihdr, GrayPng& png) {
  if (!ihdr.is("IHDR") || ihdr.length != 13) return false;
  const uint8_t* p = ihdr.data;
  const uint32_t width = read_be32(p), height = read_be32(p + 4);
  const int bit_depth = p[8], colour_type = p[9];
  const int compression = p[10], filter = p[11], interlace = p[12];
  if (width == 0 || height == 0 || width > kGrayPngMaxSide || height > kGrayPngMaxSide) {
    return false;
  }
  if ((bit_depth != 8 && bit_depth != 16) || colour_type != 0 || compression != 0 || filter != 0 ||
      interlace != 0) {
    return false;
  }
  png.width = static_cast<int>(width);
  png.height = static_cast<int>(height);
  png.bit_depth = bit_depth;
  png.stride = 1 + static_cast<size_t>(width) * (bit_depth / 8);
  return true;
}

/// Concatenates the data of the consecutive IDAT chunks and checks the chunks up to IEND;
/// false for a file this decoder does not take (`problem` set when it is damaged).
bool gather_idat(const uint8_t* file, size_t size, size_t offset, std::vector<uint8_t>& zlib,
                 std::string* problem) {
  zlib.clear();
  enum class Phase { kBefore, kIn, kAfter } phase = Phase::kBefore;
  for (;;) {
    Chunk chunk;
    if (!read_chunk(file, size, offset, chunk, problem)) return false;
    offset += 12 + static_cast<size_t>(chunk.length);
    if (chunk.is("IDAT")) {
      if (phase == Phase::kAfter) return false;  // IDATs apart: left to libpng
      phase = Phase::kIn;
    } else if (phase == Phase::kIn) {
      phase = Phase::kAfter;
    }
    if (chunk.is("tRNS") || chunk.is("PLTE")) return false;
    if (!chunk.critical()) continue;                           // ancillary: skipped, as libpng does
    if (!chunk.is("IDAT") && !chunk.is("IEND")) return false;  // unknown critical chunk
    if (!chunk.crc_ok()) {
      if (problem) {
        *problem = std::string("chunk ") + chunk.type + " at byte " + std::to_string(chunk.offset) +
                   ": CRC mismatch";
      }
      return false;
    }
    if (chunk.is("IEND")) {
      if (phase == Phase::kBefore && problem) *problem = "no IDAT chunk";
      return phase != Phase::kBefore;
    }
    zlib.insert(zlib.end(), chunk.data, chunk.data + chunk.length);
  }
}

struct DecompressorDeleter {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};

/// This thread's libdeflate decompressor (made once per thread).
libdeflate_decompressor* thread_decompressor() {
  thread_local std::unique_ptr<libdeflate_decompressor, DecompressorDeleter> decompressor(
      libdeflate_alloc_decompressor());
  if (!decompressor) throw std::bad_alloc();
  return decompressor.get();
}

/// Inflates the zlib stream into png.buffer (exactly height * stride bytes); false otherwise.
bool inflate_rows(const std::vector<uint8_t>& zlib, GrayPng& png, std::string* problem) {
  const size_t expected = png.stride * static_cast<size_t>(png.height);
  png.buffer.resize(expected);
  size_t in_used = 0, out_size = 0;
  const libdeflate_result result =
      libdeflate_zlib_decompress_ex(thread_decompressor(), zlib.data(), zlib.size(),
                                    png.buffer.data(), expected, &in_used, &out_size);
  if (result == LIBDEFLATE_SUCCESS && out_size == expected && in_used == zlib.size()) return true;
  if (problem) {
    if (result == LIBDEFLATE_BAD_DATA) {
      *problem = "the IDAT zlib stream is corrupt";
    } else if (result == LIBDEFLATE_SUCCESS && out_size < expected) {
      *problem = "the IDAT data holds " + std::to_string(out_size) + " of the image's " +
                 std::to_string(expected) + " bytes";
    }
  }
  return false;  // too much data, or data after the stream: left to libpng
}

/// PNG's Paeth predictor of a (left), b (up), c (up-left).
inline uint8_t paeth(int a, int b, int c) {
  const int pa = std::abs(b - c), pb = std::abs(a - c), pc = std::abs(a + b - 2 * c);
  if (pa <= pb && pa <= pc) return static_cast<uint8_t>(a);
  return static_cast<uint8_t>(pb <= pc ? b : c);
}

/// Undoes filter `type` on row[0, n) given the unfiltered row above (`prior`, zeros for the
/// first row); kBpp bytes per pixel.
template <int kBpp>
void unfilter_row(int type, uint8_t* row, const uint8_t* prior, size_t n) {
  switch (type) {
    case 1:  // Sub
      for (size_t i = kBpp; i < n; ++i) row[i] = static_cast<uint8_t>(row[i] + row[i - kBpp]);
      break;
    case 2:  // Up
      for (size_t i = 0; i < n; ++i) row[i] = static_cast<uint8_t>(row[i] + prior[i]);
      break;
    case 3:  // Average
      for (size_t i = 0; i < kBpp && i < n; ++i) {
        row[i] = static_cast<uint8_t>(row[i] + (prior[i] >> 1));
      }
      for (size_t i = kBpp; i < n; ++i) {
        row[i] = static_cast<uint8_t>(row[i] + ((row[i - kBpp] + prior[i]) >> 1));
      }
      break;
    case 4:  // Paeth
      for (size_t i = 0; i < kBpp && i < n; ++i) row[i] = static_cast<uint8_t>(row[i] + prior[i]);
      for (size_t i = kBpp; i < n; ++i) {
        row[i] = static_cast<uint8_t>(row[i] + paeth(row[i - kBpp], prior[i], prior[i - kBpp]));
      }
      break;
    default:  // None
      break;
  }
}

/// Undoes the filters of every row of png.buffer in place; false on a filter byte above 4.
bool unfilter(GrayPng& png, std::string* problem) {
  const size_t n = png.stride - 1;
  const std::vector<uint8_t> zeros(n, 0);
  for (int v = 0; v < png.height; ++v) {
    uint8_t* line = png.buffer.data() + static_cast<size_t>(v) * png.stride;
    const int type = line[0];
    if (type > 4) {
      if (problem) {
        *problem = "row " + std::to_string(v) + " has filter type " + std::to_string(type);
      }
      return false;
    }
    const uint8_t* prior = v == 0 ? zeros.data() : line - png.stride + 1;
    if (png.bit_depth == 8) {
      unfilter_row<1>(type, line + 1, prior, n);
    } else {
      unfilter_row<2>(type, line + 1, prior, n);
    }
  }
  return true;
}

}  // namespace

bool decode_gray_png(const uint8_t* data, size_t size, GrayPng& png, std::string* problem) {
  if (problem) problem->clear();
  if (size < 8 || std::memcmp(data, kSignature, 8) != 0) return false;
  Chunk ihdr;
  if (!read_chunk(data, size, 8, ihdr, problem) || !read_header(ihdr, png)) return false;
  if (!ihdr.crc_ok()) {
    if (problem) *problem = "chunk IHDR: CRC mismatch";
    return false;
  }
  thread_local std::vector<uint8_t> zlib;  // this thread's IDAT data, reused between calls
  if (!gather_idat(data, size, 8 + 12 + 13, zlib, problem)) return false;
  return inflate_rows(zlib, png, problem) && unfilter(png, problem);
}

}  // namespace rdpn
