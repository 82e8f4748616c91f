#pragma once
// Pieces shared by the project's two run-length zlib encoders (image_io.cc: mask PNGs,
// run_deflate.cc: label EXR chunks): finding runs of equal bytes and the Adler-32 checksum of a
// run in closed form (RFC 1950).
#include <cstddef>
#include <cstdint>
#include <cstring>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace rdpn {

inline constexpr uint32_t kAdlerBase = 65521;

/// Length of the run of bytes equal to `value` at the start of p[0, n) (16 bytes compared at a
/// time where SSE2 is there, 8 otherwise; never reads past p + n).
inline size_t run_length(const uint8_t* p, size_t n, uint8_t value) {
  size_t i = 0;
#if defined(__SSE2__)
  const __m128i wanted = _mm_set1_epi8(static_cast<char>(value));
  for (; i + 16 <= n; i += 16) {
    const __m128i bytes = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + i));
    const unsigned differ =
        static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(bytes, wanted))) ^ 0xFFFFu;
    if (differ) return i + static_cast<size_t>(__builtin_ctz(differ));
  }
#endif
  const uint64_t pattern = 0x0101010101010101ull * value;
  for (; i + 8 <= n; i += 8) {
    uint64_t word;
    std::memcpy(&word, p + i, 8);
    const uint64_t differ = word ^ pattern;
    if (differ) return i + static_cast<size_t>(__builtin_ctzll(differ) >> 3);
  }
  while (i < n && p[i] == value) ++i;
  return i;
}

/// Adds `run` bytes equal to `value` to the Adler-32 sums (s1, s2), which must be reduced
/// (< kAdlerBase) on entry; they are reduced on return.
inline void adler32_add_run(uint64_t& s1, uint64_t& s2, uint64_t value, uint64_t run) {
  s2 = (s2 + run * s1 + value * (run * (run + 1) / 2)) % kAdlerBase;
  s1 = (s1 + run * value) % kAdlerBase;
}

}  // namespace rdpn
