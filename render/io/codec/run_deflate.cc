#include "render/io/codec/run_deflate.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <vector>

#include "render/io/codec/byte_runs.h"
#include "render/util/error.h"
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace rdpn {

namespace {

// The stream is made in two passes: the input is cut into tokens (0..255 literals, 256 +
// (length - 3) distance-1 matches) while the symbol frequencies and the Adler-32 checksum are
// counted; then the Huffman codes are built and every token is written with one table look-up.

/// LSB-first bit output of deflate into a buffer the caller sized with 8 bytes of slack: every
/// put stores a whole 64-bit word (little-endian, as x86 and the format's bit order want) and
/// advances by the complete bytes.
class BitWriter {
 public:
  explicit BitWriter(uint8_t* out) : begin_(out), out_(out) {}
  /// Appends the `count` low bits of `value` (count <= 56, value < 2^count).
  void put(uint64_t value, int count) {
    bits_ |= value << count_;
    count_ += count;
    std::memcpy(out_, &bits_, 8);
    out_ += count_ >> 3;
    bits_ >>= count_ & ~7;  // < 64: count_ <= 7 + 56
    count_ &= 7;
  }
  void byte(uint8_t value) { put(value, 8); }
  /// Pads to a byte boundary and returns the bytes written.
  size_t finish() {
    if (count_ > 0) *out_++ = static_cast<uint8_t>(bits_ & 0xff);
    bits_ = 0;
    count_ = 0;
    return static_cast<size_t>(out_ - begin_);
  }

 private:
  uint8_t* begin_;
  uint8_t* out_;
  uint64_t bits_ = 0;
  int count_ = 0;  // < 8 between puts
};

/// Huffman code lengths (at most `limit` bits) of symbols with frequencies `freq`; symbols with
/// frequency 0 get length 0. At least two symbols must be used (callers make sure of it), so the
/// code is complete, as zlib's inflate wants.
std::vector<uint8_t> huffman_lengths(std::vector<uint32_t> freq, int limit) {
  constexpr size_t kMaxSymbols = 286;  // deflate's literal/length alphabet, the largest here
  const size_t n = freq.size();
  RDPN_CHECK(n <= kMaxSymbols) << "Huffman code of " << n << " symbols";
  std::vector<uint8_t> lengths(n, 0);
  // Fixed buffers: nodes 0..m-1 are leaves (in sorted order), m.. are internal.
  std::array<uint64_t, kMaxSymbols> keys;
  std::array<uint64_t, 2 * kMaxSymbols> weight;
  std::array<int, 2 * kMaxSymbols> parent, depth;
  while (true) {
    // Two-queue Huffman construction over the used symbols sorted by (frequency, symbol): one
    // key per symbol, frequency above the symbol's 9 bits.
    size_t m = 0;
    for (size_t s = 0; s < n; ++s) {
      if (freq[s]) keys[m++] = (static_cast<uint64_t>(freq[s]) << 9) | s;
    }
    RDPN_CHECK(m >= 2) << "Huffman code of " << m << " symbols";
    std::sort(keys.begin(), keys.begin() + m);
    for (size_t i = 0; i < m; ++i) weight[i] = keys[i] >> 9;
    std::fill_n(parent.begin(), 2 * m - 1, -1);
    size_t next_leaf = 0, next_inner = m, made = m;
    auto take = [&]() {
      if (next_leaf < m && (next_inner >= made || weight[next_leaf] <= weight[next_inner])) {
        return next_leaf++;
      }
      return next_inner++;
    };
    while (made < 2 * m - 1) {
      const size_t a = take(), b = take();
      weight[made] = weight[a] + weight[b];
      parent[a] = parent[b] = static_cast<int>(made);
      ++made;
    }
    int longest = 0;
    for (size_t i = 2 * m - 1; i-- > 0;) {
      depth[i] = parent[i] >= 0 ? depth[parent[i]] + 1 : 0;
      if (i < m) longest = std::max(longest, depth[i]);
    }
    if (longest <= limit) {
      for (size_t i = 0; i < m; ++i) lengths[keys[i] & 511] = static_cast<uint8_t>(depth[i]);
      return lengths;
    }
    // Too deep: flatten the distribution and try again (deterministic, rarely needed).
    for (uint32_t& f : freq) {
      if (f) f = (f >> 1) | 1;
    }
  }
}

/// Canonical codes of RFC 1951 section 3.2.2, bit-reversed for LSB-first output.
std::vector<uint16_t> canonical_codes(const std::vector<uint8_t>& lengths) {
  int count[16] = {0};
  for (uint8_t length : lengths) ++count[length];
  count[0] = 0;
  int next[16] = {0};
  int code = 0;
  for (int bits = 1; bits < 16; ++bits) {
    code = (code + count[bits - 1]) << 1;
    next[bits] = code;
  }
  std::vector<uint16_t> codes(lengths.size(), 0);
  for (size_t s = 0; s < lengths.size(); ++s) {
    const int length = lengths[s];
    if (!length) continue;
    int value = next[length]++, reversed = 0;
    for (int bit = 0; bit < length; ++bit) reversed |= ((value >> bit) & 1) << (length - 1 - bit);
    codes[s] = static_cast<uint16_t>(reversed);
  }
  return codes;
}

/// Deflate's length symbols: for a match length 3..258, its symbol (257..285), extra bits and
/// their value.
struct LengthCode {
  uint16_t symbol;
  uint8_t extra_bits;
  uint16_t extra;
};

const std::array<LengthCode, 259>& length_codes() {
  static const std::array<LengthCode, 259> table = [] {
    static constexpr int kBase[29] = {3,  4,  5,  6,   7,   8,   9,   10,  11, 13,
                                      15, 17, 19, 23,  27,  31,  35,  43,  51, 59,
                                      67, 83, 99, 115, 131, 163, 195, 227, 258};
    static constexpr int kExtra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                       2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
    std::array<LengthCode, 259> codes{};
    for (int symbol = 0; symbol < 29; ++symbol) {
      const int last = symbol == 28 ? 258 : kBase[symbol + 1] - 1;
      for (int length = kBase[symbol]; length <= last && length <= 258; ++length) {
        codes[length] = {static_cast<uint16_t>(257 + symbol), static_cast<uint8_t>(kExtra[symbol]),
                         static_cast<uint16_t>(length - kBase[symbol])};
      }
    }
    return codes;
  }();
  return table;
}

/// Tokens of a byte stream fed in pieces, with their symbol frequencies and the stream's
/// Adler-32 (RFC 1950). The tokens depend only on the concatenation of the pieces: a run that
/// crosses pieces is held back (pending) until it ends.
class Tokeniser {
 public:
  explicit Tokeniser(uint16_t* tokens) : token_(tokens) {}

  /// Appends data[0, n), cut into tokens as run_deflate.h describes.
  void feed(const uint8_t* data, size_t n) {
    if (n == 0) return;
    size_t i = 1;
    if (!started_) {
      started_ = true;
      literal(data[0]);
    } else {
      // The run of last_ that may be pending goes on as far as data repeats it.
      const size_t same = run_length(data, n, last_);
      run_ += same;
      if (same == n) return;
      flush_run();
      literal(data[same]);
      i = same + 1;
    }
    while (i < n) {
      i = literals(data, n, i);
      if (i == n) break;
      // data[i] == data[i - 1]: a run of that byte.
      const uint8_t value = data[i];
      const size_t length = run_length(data + i, n - i, value);
      if (i + length == n) {  // it may go on in the next piece
        last_ = value;
        run_ = length;
        return;
      }
      run_of(value, length);
      i += length;
    }
    last_ = data[n - 1];
  }

  /// Appends n bytes equal to `value` (the same tokens as feed() of them, in O(1)).
  void feed_run(uint8_t value, size_t n) {
    if (n == 0) return;
    if (started_ && value == last_) {
      run_ += n;
      return;
    }
    flush_run();
    started_ = true;
    literal(value);
    last_ = value;
    run_ = n - 1;
  }

  /// Ends the stream (tokenises the pending run).
  void finish() { flush_run(); }

  uint16_t* end() const { return token_; }
  /// Frequencies of the literal/length symbols 0..285 (the end of block not counted).
  std::array<uint32_t, 286> frequencies() const {
    std::array<uint32_t, 286> freq{};
    for (int s = 0; s < 256; ++s) {
      freq[s] =
          literal_freq_[0][s] + literal_freq_[1][s] + literal_freq_[2][s] + literal_freq_[3][s];
    }
    for (int s = 256; s < 286; ++s) freq[s] = length_freq_[s - 256];
    return freq;
  }
  uint32_t adler32() const {
    return static_cast<uint32_t>(((s2_ % kAdlerBase) << 16) | (s1_ % kAdlerBase));
  }

 private:
  /// Emits the literals from data[i] (which differs from data[i - 1]) up to the next byte equal
  /// to the one before it; returns that byte's index (n when there is none).
  size_t literals(const uint8_t* data, size_t n, size_t i) {
#if defined(__SSE2__)
    while (i + 16 <= n) {
      const __m128i bytes = _mm_loadu_si128(reinterpret_cast<const __m128i*>(data + i));
      const __m128i before = _mm_loadu_si128(reinterpret_cast<const __m128i*>(data + i - 1));
      const unsigned equal =
          static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(bytes, before)));
      if (equal == 0) {
        literal_16(bytes);
        i += 16;
        continue;
      }
      const size_t count = static_cast<size_t>(__builtin_ctz(equal));
      for (size_t k = 0; k < count; ++k) literal(data[i + k]);
      return i + count;
    }
#endif
    constexpr uint64_t kOnes = 0x0101010101010101ull, kHighs = 0x8080808080808080ull;
    while (i + 8 <= n) {
      uint64_t word, before;
      std::memcpy(&word, data + i, 8);
      std::memcpy(&before, data + i - 1, 8);
      const uint64_t differ = word ^ before;
      // The lowest set high bit marks the first zero byte of `differ` (higher ones may be false).
      const uint64_t equal = (differ - kOnes) & ~differ & kHighs;
      if (equal == 0) {
        literal_word(word);
        i += 8;
        continue;
      }
      const size_t count = static_cast<size_t>(__builtin_ctzll(equal) >> 3);
      for (size_t k = 0; k < count; ++k) literal(data[i + k]);
      return i + count;
    }
    for (; i < n && data[i] != data[i - 1]; ++i) literal(data[i]);
    return i;
  }

  void literal(uint8_t value) {
    *token_++ = value;
    ++literal_freq_[0][value];
    s1_ += value;
    s2_ += s1_;
    count_pending();
  }

  /// Eight literals, the bytes of `word` from the lowest (four frequency tables, so that equal
  /// bytes do not wait for each other's counts).
  void literal_word(uint64_t word) {
    for (int k = 0; k < 8; ++k) {
      const uint8_t value = static_cast<uint8_t>(word >> (8 * k));
      token_[k] = value;
      ++literal_freq_[k & 3][value];
    }
    token_ += 8;
    // Adler-32 of the eight bytes b0..b7 at once: s2 += 8 s1 + sum (8 - k) b_k, s1 += sum b_k.
    // The bytes at even and odd k as 16-bit lanes; a product's top lane sums lane x weight.
    constexpr uint64_t kLanes = 0x00FF00FF00FF00FFull;
    const uint64_t even = word & kLanes, odd = (word >> 8) & kLanes;
    const uint64_t sum = ((even + odd) * 0x0001000100010001ull) >> 48;
    const uint64_t weighted =
        ((even * 0x0008000600040002ull) >> 48) + ((odd * 0x0007000500030001ull) >> 48);
    s2_ += 8 * s1_ + weighted;
    s1_ += sum;
    pending_ += 7;
    count_pending();
  }

#if defined(__SSE2__)
  /// Sixteen literals, the bytes of `bytes` from the lowest: what 16 literal() calls do.
  void literal_16(__m128i bytes) {
    const __m128i zero = _mm_setzero_si128();
    const __m128i low = _mm_unpacklo_epi8(bytes, zero), high = _mm_unpackhi_epi8(bytes, zero);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(token_), low);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(token_ + 8), high);
    token_ += 16;
    const uint64_t first = static_cast<uint64_t>(_mm_cvtsi128_si64(bytes));
    const uint64_t second =
        static_cast<uint64_t>(_mm_cvtsi128_si64(_mm_unpackhi_epi64(bytes, bytes)));
    for (int k = 0; k < 8; ++k) ++literal_freq_[k & 3][static_cast<uint8_t>(first >> (8 * k))];
    for (int k = 0; k < 8; ++k) ++literal_freq_[k & 3][static_cast<uint8_t>(second >> (8 * k))];
    // Adler-32 of the sixteen bytes b0..b15: s2 += 16 s1 + sum (16 - k) b_k, s1 += sum b_k.
    const __m128i sums = _mm_sad_epu8(bytes, zero);
    const uint64_t sum = static_cast<uint64_t>(_mm_cvtsi128_si64(sums)) +
                         static_cast<uint64_t>(_mm_cvtsi128_si64(_mm_unpackhi_epi64(sums, sums)));
    const __m128i weighted =
        _mm_add_epi32(_mm_madd_epi16(low, _mm_setr_epi16(16, 15, 14, 13, 12, 11, 10, 9)),
                      _mm_madd_epi16(high, _mm_setr_epi16(8, 7, 6, 5, 4, 3, 2, 1)));
    const __m128i pairs = _mm_add_epi32(weighted, _mm_shuffle_epi32(weighted, 0x4E));
    const __m128i total = _mm_add_epi32(pairs, _mm_shuffle_epi32(pairs, 0xB1));
    s2_ += 16 * s1_ + static_cast<uint32_t>(_mm_cvtsi128_si32(total));
    s1_ += sum;
    pending_ += 15;
    count_pending();
  }
#endif

  /// Reduces the checksum sums before they could overflow (every 2^16 unreduced bytes).
  void count_pending() {
    if (++pending_ < (1u << 16)) return;
    s1_ %= kAdlerBase;
    s2_ %= kAdlerBase;
    pending_ = 0;
  }

  /// `length` more bytes equal to `value`, which is also the byte before them.
  void run_of(uint8_t value, size_t length) {
    s1_ %= kAdlerBase;
    s2_ %= kAdlerBase;
    pending_ = 0;
    adler32_add_run(s1_, s2_, value, length);
    const std::array<LengthCode, 259>& codes = length_codes();
    while (length >= 3) {
      size_t piece = std::min<size_t>(length, 258);
      if (length > 258 && length - 258 < 3) piece = length - 3;
      *token_++ = static_cast<uint16_t>(256 + piece - 3);
      ++length_freq_[codes[piece].symbol - 256];
      length -= piece;
    }
    for (; length > 0; --length) {
      *token_++ = value;
      ++literal_freq_[0][value];
    }
  }

  void flush_run() {
    if (run_ == 0) return;
    run_of(last_, run_);
    run_ = 0;
  }

  uint16_t* token_;
  bool started_ = false;  // a byte was fed
  uint8_t last_ = 0;      // the last byte fed
  size_t run_ = 0;        // bytes equal to last_ after its token, not tokenised yet
  uint32_t literal_freq_[4][256] = {};
  uint32_t length_freq_[30] = {};
  uint64_t s1_ = 1, s2_ = 0;
  uint32_t pending_ = 0;
};

}  // namespace

size_t run_zlib_bound(size_t n) {
  return 2 * n + 1024;  // <= 15 bits per byte, the block header, the checksum and the slack
}

size_t run_zlib_compress(const uint8_t* data, size_t n, uint8_t* out) {
  const BytePiece piece{data, n, 0};
  return run_zlib_compress_pieces(&piece, 1, out);
}

size_t run_zlib_compress_pieces(const BytePiece* pieces, size_t piece_count, uint8_t* out) {
  size_t n = 0;
  for (size_t p = 0; p < piece_count; ++p) n += pieces[p].size;
  thread_local std::vector<uint16_t> token_buffer;
  if (token_buffer.size() < n + 1) token_buffer.resize(n + 1);
  Tokeniser tokeniser(token_buffer.data());
  for (size_t p = 0; p < piece_count; ++p) {
    const BytePiece& piece = pieces[p];
    if (piece.data) {
      tokeniser.feed(piece.data, piece.size);
    } else {
      tokeniser.feed_run(piece.fill, piece.size);
    }
  }
  tokeniser.finish();
  const uint16_t* const tokens = token_buffer.data();
  const uint16_t* const token = tokeniser.end();
  std::array<uint32_t, 286> freq = tokeniser.frequencies();
  const std::array<LengthCode, 259>& lengths = length_codes();
  ++freq[256];  // end of block
  if (std::count_if(freq.begin(), freq.end(), [](uint32_t f) { return f != 0; }) < 2) {
    ++freq[0];  // a complete code needs two symbols (only for an empty input)
  }

  const std::vector<uint8_t> lit_lengths =
      huffman_lengths(std::vector<uint32_t>(freq.begin(), freq.end()), 15);
  const std::vector<uint16_t> lit_codes = canonical_codes(lit_lengths);
  // Distance codes 0 and 1, one bit each (a complete code; only distance 1, code 0, is used).
  const std::array<uint8_t, 2> dist_lengths = {1, 1};
  int hlit = 286;
  while (hlit > 257 && lit_lengths[hlit - 1] == 0) --hlit;
  const int hdist = 2;

  // The code lengths, run-length coded with symbols 16, 17, 18 (RFC 1951 section 3.2.7).
  std::vector<uint8_t> all(lit_lengths.begin(), lit_lengths.begin() + hlit);
  all.insert(all.end(), dist_lengths.begin(), dist_lengths.end());
  struct CodeLength {
    uint8_t symbol, extra_bits, extra;
  };
  std::vector<CodeLength> cl_tokens;
  std::vector<uint32_t> cl_freq(19, 0);
  for (size_t k = 0; k < all.size();) {
    const uint8_t length = all[k];
    size_t repeat = 1;
    while (k + repeat < all.size() && all[k + repeat] == length) ++repeat;
    size_t left = repeat;
    if (length == 0) {
      while (left >= 11) {
        const size_t take = std::min<size_t>(left, 138);
        cl_tokens.push_back({18, 7, static_cast<uint8_t>(take - 11)});
        left -= take;
      }
      if (left >= 3) {
        cl_tokens.push_back({17, 3, static_cast<uint8_t>(left - 3)});
        left = 0;
      }
    } else {
      cl_tokens.push_back({length, 0, 0});
      --left;
      while (left >= 3) {
        const size_t take = std::min<size_t>(left, 6);
        cl_tokens.push_back({16, 2, static_cast<uint8_t>(take - 3)});
        left -= take;
      }
    }
    for (; left > 0; --left) cl_tokens.push_back({length, 0, 0});
    k += repeat;
  }
  for (const CodeLength& t : cl_tokens) ++cl_freq[t.symbol];
  if (std::count_if(cl_freq.begin(), cl_freq.end(), [](uint32_t f) { return f != 0; }) < 2) {
    ++cl_freq[cl_freq[0] ? 1 : 0];  // keep the code-length code complete
  }
  const std::vector<uint8_t> cl_lengths = huffman_lengths(cl_freq, 7);
  const std::vector<uint16_t> cl_codes = canonical_codes(cl_lengths);
  static constexpr int kOrder[19] = {16, 17, 18, 0, 8,  7, 9,  6, 10, 5,
                                     11, 4,  12, 3, 13, 2, 14, 1, 15};
  int hclen = 19;
  while (hclen > 4 && cl_lengths[kOrder[hclen - 1]] == 0) --hclen;

  // Every token's code (and a match's extra bits and distance bit) as one (bits, count) pair.
  uint32_t token_bits[256 + 256];
  uint8_t token_count[256 + 256];
  for (int t = 0; t < 256; ++t) {
    token_bits[t] = lit_codes[t];
    token_count[t] = lit_lengths[t];
  }
  for (int length = 3; length <= 258; ++length) {
    const LengthCode& code = lengths[length];
    const int t = 256 + length - 3;
    const int count = lit_lengths[code.symbol];
    // Then the extra bits, then distance code 0 (one bit, 0).
    token_bits[t] = lit_codes[code.symbol] | (static_cast<uint32_t>(code.extra) << count);
    token_count[t] = static_cast<uint8_t>(count + code.extra_bits + 1);
  }

  BitWriter bits(out);
  bits.byte(0x78);  // deflate, 32 KiB window
  bits.byte(0x01);  // (0x7801 % 31 == 0), no dictionary, "fastest"
  bits.put(1, 1);   // BFINAL
  bits.put(2, 2);   // BTYPE = 10: dynamic Huffman
  bits.put(static_cast<uint32_t>(hlit - 257), 5);
  bits.put(static_cast<uint32_t>(hdist - 1), 5);
  bits.put(static_cast<uint32_t>(hclen - 4), 4);
  for (int k = 0; k < hclen; ++k) bits.put(cl_lengths[kOrder[k]], 3);
  for (const CodeLength& t : cl_tokens) {
    bits.put(cl_codes[t.symbol], cl_lengths[t.symbol]);
    if (t.extra_bits) bits.put(t.extra, t.extra_bits);
  }
  // Four tokens per put where they fit in 56 bits (literals mostly do), else two and two (at
  // most 2 x 21 bits each).
  const uint16_t* t = tokens;
  auto pair = [&](const uint16_t* at, int& count) {
    count = token_count[at[0]] + token_count[at[1]];
    return token_bits[at[0]] | (static_cast<uint64_t>(token_bits[at[1]]) << token_count[at[0]]);
  };
  for (; t + 4 <= token; t += 4) {
    int low_count, high_count;
    const uint64_t low = pair(t, low_count), high = pair(t + 2, high_count);
    if (low_count + high_count <= 56) {
      bits.put(low | (high << low_count), low_count + high_count);
    } else {
      bits.put(low, low_count);
      bits.put(high, high_count);
    }
  }
  for (; t < token; ++t) bits.put(token_bits[*t], token_count[*t]);
  bits.put(lit_codes[256], lit_lengths[256]);
  size_t size = bits.finish();
  const uint32_t adler = tokeniser.adler32();
  for (int shift = 24; shift >= 0; shift -= 8) out[size++] = static_cast<uint8_t>(adler >> shift);
  return size;
}

}  // namespace rdpn
