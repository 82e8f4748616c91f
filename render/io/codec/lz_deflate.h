#pragma once
// A zlib stream (RFC 1950) of a byte buffer by libdeflate's LZ77 + Huffman compressor (Debian's
// libdeflate-dev): for data with repeats that are not runs (the label EXR's coded float planes,
// label_file.cc version 2), where run_deflate.h's runs-only coder leaves bytes on the table. The
// stream is a pure function of the input bytes and the level (for one libdeflate version); any
// zlib inflater decodes it.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace rdpn {

/// The zlib stream of data[0, n) at libdeflate compression `level` (1 fastest .. 12 smallest)
/// into `out` (resized to the stream's size). Thread-safe (one compressor per thread and level).
void lz_zlib_compress(const uint8_t* data, size_t n, int level, std::vector<uint8_t>& out);

}  // namespace rdpn
