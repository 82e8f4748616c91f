#pragma once
// A zlib stream (RFC 1950) of a byte buffer made for data that is mostly runs (the label EXR's
// ZIP chunks, label_file.cc): one dynamic-Huffman deflate block (RFC 1951) of literals and
// distance-1 matches, which is what zlib's Z_RLE strategy emits. Any zlib inflater decodes it.
//
// The stream is a pure function of the input bytes: a byte equal to the one before it starts a
// run, which is coded as matches of distance 1 (258 bytes at most each, a last piece of 1 or 2
// bytes as literals; a run of 259 or 260 bytes ends with a match of length - 3 and 3 bytes more);
// every other byte is a literal. Huffman code lengths are limited to 15 bits (7 for the code
// length code) by flattening the frequencies (f -> f / 2 | 1) until the tree is shallow enough.
#include <cstddef>
#include <cstdint>

namespace rdpn {

/// Bytes that run_zlib_compress may write for an input of n bytes (including 8 bytes of slack
/// that it may store past the end of the stream).
size_t run_zlib_bound(size_t n);

/// Writes the zlib stream of data[0, n) described above to `out` (run_zlib_bound(n) bytes) and
/// returns its size. Thread-safe.
size_t run_zlib_compress(const uint8_t* data, size_t n, uint8_t* out);

/// A piece of the input of run_zlib_compress_pieces: `size` bytes at `data`, or, when `data` is
/// null, `size` bytes equal to `fill`.
struct BytePiece {
  const uint8_t* data = nullptr;
  size_t size = 0;
  uint8_t fill = 0;
};

/// The same stream as run_zlib_compress of the concatenation of pieces[0, count) (n bytes in
/// all), without making the concatenation: a piece of `fill` bytes costs O(1). `out` holds
/// run_zlib_bound(n) bytes. Thread-safe.
size_t run_zlib_compress_pieces(const BytePiece* pieces, size_t count, uint8_t* out);

}  // namespace rdpn
