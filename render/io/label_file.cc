#include "render/io/label_file.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfCompression.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfLineOrder.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <exception>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <string>
#include <system_error>
#include <type_traits>
#include <vector>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "render/io/codec/lz_deflate.h"
#include "render/io/codec/run_deflate.h"
#include "render/io/exr_header_check.h"
#include "render/util/atomic_file.h"
#include "render/util/error.h"

namespace rdpn {
namespace fs = std::filesystem;

namespace {

struct ChannelSpec {
  const char* name;
  Imf::PixelType type;
};

// The channels of a label file, in the order of LabelImage's maps (label_file.h).
constexpr std::array<ChannelSpec, 9> kChannels{{
    {"instance", Imf::UINT},
    {"depth", Imf::FLOAT},
    {"obj.X", Imf::FLOAT},
    {"obj.Y", Imf::FLOAT},
    {"obj.Z", Imf::FLOAT},
    {"region", Imf::UINT},
    {"residual.X", Imf::FLOAT},
    {"residual.Y", Imf::FLOAT},
    {"residual.Z", Imf::FLOAT},
}};

// Version 2 (label_file.h): the coded float maps, in the order of LabelImage's maps, and the
// stored uint maps. Channel names are "<map>.dhi" and "<map>.dlo".
constexpr std::array<const char*, 4> kCodedMaps{"depth", "obj.X", "obj.Y", "obj.Z"};
constexpr std::array<const char*, 2> kCompactUintMaps{"instance", "region"};
constexpr const char* kVersionAttribute = "rdpnLabelVersion";
// Version 4's header attributes: the camera matrix and each instance's pose ("rdpnPose.<i>").
constexpr const char* kCameraAttribute = "rdpnCameraK";
constexpr const char* kPoseAttributePrefix = "rdpnPose.";

std::string pose_attribute(size_t instance) {
  return kPoseAttributePrefix + std::to_string(instance);
}

/// Version 4's zigzag code of a 32-bit difference: small magnitudes of either sign -> small
/// numbers, (d << 1) ^ (d >> 31) with d as int32; unzigzag() inverts it.
uint32_t zigzag(uint32_t d) {
  return (d << 1) ^ (0u - (d >> 31));
}
uint32_t unzigzag(uint32_t z) {
  return (z >> 1) ^ (0u - (z & 1u));
}

uint32_t float_bits(float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, 4);
  return bits;
}

const char* type_name(Imf::PixelType type) {
  switch (type) {
    case Imf::UINT:
      return "UINT";
    case Imf::HALF:
      return "HALF";
    case Imf::FLOAT:
      return "FLOAT";
    default:
      return "an unknown pixel type";
  }
}

/// Pointer to the first element of the map of channel `index` (kChannels order).
template <typename Labels>
auto* channel_data(Labels& labels, size_t index) {
  using Float = std::conditional_t<std::is_const_v<Labels>, const float, float>;
  using Uint = std::conditional_t<std::is_const_v<Labels>, const uint32_t, uint32_t>;
  using Byte = std::conditional_t<std::is_const_v<Labels>, const char, char>;
  Float* floats[] = {nullptr,
                     labels.depth_mm.data(),
                     labels.obj_x.data(),
                     labels.obj_y.data(),
                     labels.obj_z.data(),
                     nullptr,
                     labels.res_x.data(),
                     labels.res_y.data(),
                     labels.res_z.data()};
  Uint* uints[] = {labels.instance.data(), nullptr, nullptr, nullptr, nullptr,
                   labels.region.data(),   nullptr, nullptr, nullptr};
  return floats[index] ? reinterpret_cast<Byte*>(floats[index])
                       : reinterpret_cast<Byte*>(uints[index]);
}

Imf::FrameBuffer frame_buffer(char* const* bases, int width) {
  Imf::FrameBuffer buffer;
  for (size_t i = 0; i < kChannels.size(); ++i) {
    constexpr size_t kStride = sizeof(float);
    static_assert(sizeof(float) == sizeof(uint32_t));
    buffer.insert(kChannels[i].name, Imf::Slice(kChannels[i].type, bases[i], kStride,
                                                kStride * static_cast<size_t>(width)));
  }
  return buffer;
}

void check_sizes(const LabelImage& labels, LabelFormat format) {
  const size_t n = labels.pixel_count();
  RDPN_CHECK(labels.width > 0 && labels.height > 0)
      << "label image of " << labels.width << " x " << labels.height;
  for (const auto* map : {&labels.depth_mm, &labels.obj_x, &labels.obj_y, &labels.obj_z}) {
    RDPN_CHECK(map->size() == n) << "a float map has " << map->size() << " pixels, not " << n;
  }
  if (format == LabelFormat::kPlain) {
    for (const auto* map : {&labels.res_x, &labels.res_y, &labels.res_z}) {
      RDPN_CHECK(map->size() == n) << "a residual map has " << map->size() << " pixels, not " << n;
    }
  }
  for (const auto* map : {&labels.instance, &labels.region}) {
    RDPN_CHECK(map->size() == n) << "a uint map has " << map->size() << " pixels, not " << n;
  }
}

void check_extent(const LabelImage& labels, const LabelExtent& extent) {
  if (!extent.known()) return;
  RDPN_CHECK(extent.begin.size() == static_cast<size_t>(labels.height) &&
             extent.end.size() == extent.begin.size())
      << "label extent of " << extent.begin.size() << " rows for " << labels.height;
  for (size_t v = 0; v < extent.begin.size(); ++v) {
    RDPN_CHECK(0 <= extent.begin[v] && extent.begin[v] <= extent.end[v] &&
               extent.end[v] <= labels.width)
        << "label extent of row " << v << ": [" << extent.begin[v] << ", " << extent.end[v] << ")";
  }
}

// --- writing: OpenEXR's scanline ZIP layout, with a fast run-length deflate ---------------------
//
// The file is what OpenEXR writes for this header (openexr.com, "OpenEXR File Layout"): magic and
// version, the header attributes in name order, the line offset table, then one chunk per 16
// scan lines. A ZIP chunk is a zlib stream of the chunk's pixel bytes after OpenEXR's ZIP
// preprocessing (bytes split into even and odd halves, then differences + 128); a chunk whose
// stream would not be smaller than its pixel bytes holds the pixel bytes themselves, as OpenEXR
// does. The zlib stream is made here, not by zlib (run_deflate.h): one dynamic-Huffman deflate
// block of literals and distance-1 matches (runs), as zlib's Z_RLE strategy emits; chunks of zeros
// only (background) reuse one stream per size. Label files are mostly zero (runs after the
// preprocessing), so the files are about 3 % larger than with zlib level 1 and 10 % larger than
// with OpenEXR's default (level 4), and written about 10 times faster (LM-O frames:
// tests/bench/labels_bench.cc). Any zlib inflater, hence any OpenEXR reader, decodes them.

constexpr int kZipLines = 16;  // scan lines per ZIP chunk (OpenEXR's ZIP_COMPRESSION)

class ByteWriter {
 public:
  explicit ByteWriter(std::string& out) : out_(out) {}
  void bytes(const void* data, size_t n) { out_.append(static_cast<const char*>(data), n); }
  void u8(uint8_t value) { out_.push_back(static_cast<char>(value)); }
  void i32(int32_t value) { bytes(&value, 4); }  // little-endian, as the format (and x86)
  void u64(uint64_t value) { bytes(&value, 8); }
  void f32(float value) { bytes(&value, 4); }
  void f64(double value) { bytes(&value, 8); }
  void str(const char* text) { bytes(text, std::strlen(text) + 1); }
  void attribute(const char* name, const char* type, int32_t size) {
    str(name);
    str(type);
    i32(size);
  }

 private:
  std::string& out_;
};

/// OpenEXR's ZIP preprocessing of a chunk's pixel bytes p[0, n), fed in pieces of even length:
/// s = the bytes of p at even offsets, then those at odd offsets; out[0] = s[0] and
/// out[k] = s[k] - s[k - 1] + 128 (mod 256). Both steps in one pass over p. The result is given
/// as pieces for run_zlib_compress_pieces (run_deflate.h): the bytes that depend on the input are
/// written to two buffers (the even half's and the odd half's), the 128s that zeros after zeros
/// give are pieces of `fill` 128 that take no memory.
class ZipPredictor {
 public:
  /// `even` and `odd` receive at most n / 2 bytes each, n being the total length of the pieces
  /// (even); `even_pieces` and `odd_pieces` are emptied and describe the two halves.
  ZipPredictor(uint8_t* even, uint8_t* odd, std::vector<BytePiece>& even_pieces,
               std::vector<BytePiece>& odd_pieces)
      : even_(even),
        odd_(odd),
        odd_begin_(odd),
        even_pieces_(even_pieces),
        odd_pieces_(odd_pieces) {
    even_pieces_.clear();
    odd_pieces_.clear();
  }

  void feed(const uint8_t* piece, size_t bytes) {
    if (bytes == 0) return;
    if (first_) {
      first_odd_ = piece[1];
      first_ = false;
    }
    uint8_t* const even_begin = even_;
    uint8_t* const odd_begin = odd_;
    size_t k = 0;
#if defined(__SSE2__)
    if (bytes >= 32) {
      const __m128i low = _mm_set1_epi16(0x00FF);
      // The byte before each vector, in its lane 15.
      __m128i before_even = _mm_slli_si128(_mm_cvtsi32_si128(previous_even_), 15);
      __m128i before_odd = _mm_slli_si128(_mm_cvtsi32_si128(previous_odd_), 15);
      for (; k + 32 <= bytes; k += 32) {
        const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(piece + k));
        const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(piece + k + 16));
        const __m128i even = _mm_packus_epi16(_mm_and_si128(a, low), _mm_and_si128(b, low));
        const __m128i odd = _mm_packus_epi16(_mm_srli_epi16(a, 8), _mm_srli_epi16(b, 8));
        store_differences(even, before_even, even_);
        store_differences(odd, before_odd, odd_);
        even_ += 16;
        odd_ += 16;
      }
      previous_even_ = static_cast<uint8_t>(_mm_extract_epi16(before_even, 7) >> 8);
      previous_odd_ = static_cast<uint8_t>(_mm_extract_epi16(before_odd, 7) >> 8);
    }
#endif
    for (; k < bytes; k += 2) {
      *even_++ = static_cast<uint8_t>(piece[k] - previous_even_ + 128);
      *odd_++ = static_cast<uint8_t>(piece[k + 1] - previous_odd_ + 128);
      previous_even_ = piece[k];
      previous_odd_ = piece[k + 1];
    }
    add_bytes(even_pieces_, even_begin, bytes / 2);
    add_bytes(odd_pieces_, odd_begin, bytes / 2);
  }

  /// The same as feed() of `bytes` zero bytes, without reading them: in each half one byte
  /// (128 - the byte before), then bytes / 2 - 1 of 128.
  void feed_zeros(size_t bytes) {
    if (bytes == 0) return;
    if (first_) {
      first_odd_ = 0;
      first_ = false;
    }
    const size_t half = bytes / 2;
    *even_ = static_cast<uint8_t>(128 - previous_even_);
    *odd_ = static_cast<uint8_t>(128 - previous_odd_);
    add_bytes(even_pieces_, even_++, 1);
    add_bytes(odd_pieces_, odd_++, 1);
    add_run(even_pieces_, half - 1);
    add_run(odd_pieces_, half - 1);
    previous_even_ = previous_odd_ = 0;
  }

  /// Completes the first odd byte, whose predecessor is the last even one (the first odd byte is
  /// always the first byte of `odd`).
  void finish() {
    if (!first_) *odd_begin_ = static_cast<uint8_t>(first_odd_ - previous_even_ + 128);
  }

 private:
  static void add_bytes(std::vector<BytePiece>& pieces, const uint8_t* at, size_t size) {
    if (size == 0) return;
    if (!pieces.empty() && pieces.back().data && pieces.back().data + pieces.back().size == at) {
      pieces.back().size += size;
    } else {
      pieces.push_back({at, size, 0});
    }
  }
  static void add_run(std::vector<BytePiece>& pieces, size_t size) {
    if (size == 0) return;
    if (!pieces.empty() && !pieces.back().data) {
      pieces.back().size += size;
    } else {
      pieces.push_back({nullptr, size, 128});
    }
  }
#if defined(__SSE2__)
  /// out[j] = bytes[j] - (j ? bytes[j - 1] : before[15]) + 128; then before = bytes.
  static void store_differences(__m128i bytes, __m128i& before, uint8_t* out) {
    const __m128i shifted = _mm_or_si128(_mm_slli_si128(bytes, 1), _mm_srli_si128(before, 15));
    const __m128i difference =
        _mm_add_epi8(_mm_sub_epi8(bytes, shifted), _mm_set1_epi8(static_cast<char>(0x80)));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out), difference);
    before = bytes;
  }
#endif

  uint8_t* even_;
  uint8_t* odd_;
  uint8_t* odd_begin_;
  std::vector<BytePiece>& even_pieces_;
  std::vector<BytePiece>& odd_pieces_;
  // 128 before the first byte makes out[0] = s[0]; the first odd byte is completed by finish().
  uint8_t previous_even_ = 128, previous_odd_ = 128, first_odd_ = 0;
  bool first_ = true;
};

bool all_zero(const char* data, size_t n) {
  uint64_t any = 0;
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    uint64_t word;
    std::memcpy(&word, data + i, 8);
    any |= word;
  }
  for (; i < n; ++i) any |= static_cast<uint8_t>(data[i]);
  return any == 0;
}

/// The ZIP chunk data of n zero bytes (computed once per size, as the general path computes it).
const std::string& zero_chunk_stream(size_t n) {
  static std::mutex mutex;
  static std::map<size_t, std::string> streams;
  std::lock_guard<std::mutex> lock(mutex);
  auto found = streams.find(n);
  if (found != streams.end()) return found->second;
  std::vector<uint8_t> predicted(n, 128);
  if (n) predicted[0] = 0;
  std::vector<uint8_t> stream(run_zlib_bound(n));
  const size_t size = run_zlib_compress(predicted.data(), n, stream.data());
  std::string data = size < n ? std::string(reinterpret_cast<const char*>(stream.data()), size)
                              : std::string(n, '\0');
  return streams.emplace(n, std::move(data)).first->second;
}

/// The data of the ZIP chunk of scan lines [y0, y1): the zlib stream of the preprocessed pixel
/// bytes, or the pixel bytes themselves when that is not smaller (as OpenEXR does). The pixel
/// bytes of a line are each channel's row, in channel-name order.
void encode_zip_chunk(const std::array<const char*, kChannels.size()>& bases,
                      const std::array<size_t, kChannels.size()>& order, int width,
                      const LabelExtent& extent, int y0, int y1, std::string& out) {
  const size_t row_bytes = static_cast<size_t>(width) * 4;
  const size_t n = row_bytes * order.size() * static_cast<size_t>(y1 - y0);
  // The bytes of row y that may be non-zero: [begin, end).
  auto nonzero = [&](int y, size_t& begin, size_t& end) {
    begin = extent.known() ? 4 * static_cast<size_t>(extent.begin[y]) : 0;
    end = extent.known() ? 4 * static_cast<size_t>(extent.end[y]) : row_bytes;
  };
  // Chunks of background only (all bytes zero) are common: their stream depends only on n.
  bool zero = true;
  for (int y = y0; y < y1 && zero; ++y) {
    size_t begin, end;
    nonzero(y, begin, end);
    for (size_t c : order) {
      if (!all_zero(bases[c] + static_cast<size_t>(y) * row_bytes + begin, end - begin)) {
        zero = false;
        break;
      }
    }
  }
  if (zero) {
    out = zero_chunk_stream(n);
    return;
  }
  thread_local std::vector<uint8_t> even, odd, stream;
  thread_local std::vector<BytePiece> pieces, odd_pieces;
  even.resize(n / 2);
  odd.resize(n / 2);
  stream.resize(run_zlib_bound(n));
  ZipPredictor predictor(even.data(), odd.data(), pieces, odd_pieces);
  for (int y = y0; y < y1; ++y) {
    size_t begin, end;
    nonzero(y, begin, end);
    for (size_t c : order) {
      const auto* row =
          reinterpret_cast<const uint8_t*>(bases[c]) + static_cast<size_t>(y) * row_bytes;
      predictor.feed_zeros(begin);
      predictor.feed(row + begin, end - begin);
      predictor.feed_zeros(row_bytes - end);
    }
  }
  predictor.finish();
  pieces.insert(pieces.end(), odd_pieces.begin(), odd_pieces.end());
  const size_t size = run_zlib_compress_pieces(pieces.data(), pieces.size(), stream.data());
  if (size < n) {
    out.assign(reinterpret_cast<const char*>(stream.data()), size);
    return;
  }
  out.clear();
  out.reserve(n);
  for (int y = y0; y < y1; ++y) {
    for (size_t c : order) out.append(bases[c] + static_cast<size_t>(y) * row_bytes, row_bytes);
  }
}

/// A channel of the file's header: its name and pixel type.
struct HeaderChannel {
  const char* name;
  Imf::PixelType type;
};

/// The header of a scanline ZIP file of `channels` (in name order), width x height, with the
/// int attribute rdpnLabelVersion = `version` unless it is 1, and version 4's camera and poses
/// when `geometry` is given: magic and version, the attributes in name order, as OpenEXR's
/// Header writes them.
void write_header(ByteWriter& out, const std::vector<HeaderChannel>& channels, int width,
                  int height, int version, const LabelGeometry* geometry = nullptr) {
  out.i32(20000630);  // magic number
  out.i32(2);         // version 2, single-part scan lines, short names
  int32_t chlist_size = 1;
  for (const HeaderChannel& c : channels)
    chlist_size += static_cast<int32_t>(std::strlen(c.name)) + 1 + 16;
  out.attribute("channels", "chlist", chlist_size);
  for (const HeaderChannel& c : channels) {
    out.str(c.name);
    out.i32(static_cast<int32_t>(c.type));
    out.i32(0);  // pLinear and 3 reserved bytes
    out.i32(1);  // xSampling
    out.i32(1);  // ySampling
  }
  out.u8(0);
  out.attribute("compression", "compression", 1);
  out.u8(static_cast<uint8_t>(Imf::ZIP_COMPRESSION));
  for (const char* window : {"dataWindow", "displayWindow"}) {
    out.attribute(window, "box2i", 16);
    out.i32(0);
    out.i32(0);
    out.i32(width - 1);
    out.i32(height - 1);
  }
  out.attribute("lineOrder", "lineOrder", 1);
  out.u8(static_cast<uint8_t>(Imf::INCREASING_Y));
  out.attribute("pixelAspectRatio", "float", 4);
  out.f32(1.0f);
  // "rdpnCameraK" < "rdpnLabelVersion" < "rdpnPose.*", all between "pixelAspectRatio" and
  // "screen...".
  if (geometry) {
    const Intrinsics& c = geometry->camera;
    out.attribute(kCameraAttribute, "m33d", 9 * 8);
    for (double value : {c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0}) out.f64(value);
  }
  if (version != 1) {
    out.attribute(kVersionAttribute, "int", 4);
    out.i32(version);
  }
  if (geometry) {
    std::vector<std::pair<std::string, size_t>> poses;  // (attribute name, instance)
    for (size_t i = 1; i <= geometry->cam_from_obj.size(); ++i)
      poses.emplace_back(pose_attribute(i), i);
    std::sort(poses.begin(), poses.end());
    for (const auto& [name, instance] : poses) {
      const Pose& pose = geometry->cam_from_obj[instance - 1];
      out.attribute(name.c_str(), "m44d", 16 * 8);
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) out.f64(pose.R(r, c));
        out.f64(pose.t_mm[r]);
      }
      for (double value : {0.0, 0.0, 0.0, 1.0}) out.f64(value);
    }
  }
  out.attribute("screenWindowCenter", "v2f", 8);
  out.f32(0.0f);
  out.f32(0.0f);
  out.attribute("screenWindowWidth", "float", 4);
  out.f32(1.0f);
  out.u8(0);  // end of header
}

/// The file: `header`, the line offset table, then the chunks (each with its first line and
/// size), `chunk` filling chunk i's data for scan lines [16 i, 16 i + 16); chunks are made in
/// parallel and written in order.
std::string assemble_file(std::string file, int height,
                          const std::function<void(int y0, int y1, std::string& data)>& chunk) {
  const int chunks = (height + kZipLines - 1) / kZipLines;
  std::vector<std::string> data(chunks);
  tbb::parallel_for(0, chunks, [&](int i) {
    const int y0 = i * kZipLines;
    chunk(y0, std::min(height, y0 + kZipLines), data[i]);
  });
  ByteWriter out(file);
  uint64_t offset = file.size() + 8 * static_cast<uint64_t>(chunks);
  const uint64_t table = offset;
  for (int i = 0; i < chunks; ++i) offset += 8 + data[i].size();
  file.reserve(offset);
  offset = table;
  for (int i = 0; i < chunks; ++i) {
    out.u64(offset);
    offset += 8 + data[i].size();
  }
  for (int i = 0; i < chunks; ++i) {
    out.i32(i * kZipLines);
    out.i32(static_cast<int32_t>(data[i].size()));
    out.bytes(data[i].data(), data[i].size());
  }
  return file;
}

// Version 2's chunks with LabelCompression::kSmall: libdeflate at this level. On lmo_pbr frames
// (scripts/bench_label_files.sh) about 19 % smaller than kFast's runs-only coder, at about 2.5
// times the encoding time (bench_labels_dataset.sh).
constexpr int kSmallDeflateLevel = 6;

/// The ZIP chunk data of the pixel bytes p[0, n) (n even): the zlib stream of their
/// preprocessing (runs-only, or libdeflate's with kSmall), or the bytes themselves when that is
/// not smaller (as OpenEXR does).
void zip_chunk_of_bytes(const uint8_t* p, size_t n, LabelCompression compression,
                        std::string& out) {
  if (all_zero(reinterpret_cast<const char*>(p), n)) {
    out = zero_chunk_stream(n);
    return;
  }
  thread_local std::vector<uint8_t> predicted, stream;
  thread_local std::vector<BytePiece> pieces, odd_pieces;
  predicted.resize(n);
  ZipPredictor predictor(predicted.data(), predicted.data() + n / 2, pieces, odd_pieces);
  predictor.feed(p, n);
  predictor.finish();
  if (compression == LabelCompression::kSmall) {
    lz_zlib_compress(predicted.data(), n, kSmallDeflateLevel, stream);
  } else {
    pieces.insert(pieces.end(), odd_pieces.begin(), odd_pieces.end());
    stream.resize(run_zlib_bound(n));
    stream.resize(run_zlib_compress_pieces(pieces.data(), pieces.size(), stream.data()));
  }
  if (stream.size() < n) {
    out.assign(reinterpret_cast<const char*>(stream.data()), stream.size());
  } else {
    out.assign(reinterpret_cast<const char*>(p), n);
  }
}

std::string encode_plain_label_exr(const LabelImage& labels, const LabelExtent& extent) {
  const int width = labels.width, height = labels.height;
  // Channels in name order, as OpenEXR stores them (ChannelList is sorted by name).
  std::array<size_t, kChannels.size()> order{};
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [](size_t a, size_t b) {
    return std::strcmp(kChannels[a].name, kChannels[b].name) < 0;
  });
  std::array<const char*, kChannels.size()> bases{};
  for (size_t i = 0; i < kChannels.size(); ++i) bases[i] = channel_data(labels, i);
  std::vector<HeaderChannel> channels;
  for (size_t c : order) channels.push_back({kChannels[c].name, kChannels[c].type});
  std::string file;
  ByteWriter out(file);
  write_header(out, channels, width, height, 1);
  return assemble_file(std::move(file), height, [&](int y0, int y1, std::string& data) {
    encode_zip_chunk(bases, order, width, extent, y0, y1, data);
  });
}

/// Channel names of the coded maps: "<map>.dhi" and "<map>.dlo" (static storage).
const std::array<std::array<std::string, 2>, kCodedMaps.size()>& coded_channel_names() {
  static const auto names = [] {
    std::array<std::array<std::string, 2>, kCodedMaps.size()> n;
    for (size_t m = 0; m < kCodedMaps.size(); ++m) {
      n[m] = {std::string(kCodedMaps[m]) + ".dhi", std::string(kCodedMaps[m]) + ".dlo"};
    }
    return n;
  }();
  return names;
}

/// The float maps of kCodedMaps, in that order.
std::array<const float*, kCodedMaps.size()> coded_maps(const LabelImage& labels) {
  return {labels.depth_mm.data(), labels.obj_x.data(), labels.obj_y.data(), labels.obj_z.data()};
}

/// Version 4's predicted object coordinates of row v as float bit patterns (x, y, z), 0 where
/// the instance map is 0, from the depth as the file stores it (0 where `keep_depth` is 0) and
/// `geometry`: what the writer subtracts and the reader adds back. Only pixels [u0, u1) of the
/// row are looked at (the instance map must be 0 outside). Every instance of the row must have a
/// pose.
void predict_row(const LabelImage& labels, const uint8_t* keep_depth, const LabelGeometry& geometry,
                 int v, size_t u0, size_t u1, std::array<std::vector<uint32_t>, 3>& expected) {
  const size_t w = static_cast<size_t>(labels.width), begin = static_cast<size_t>(v) * w;
  for (auto& axis : expected) axis.assign(w, 0u);
  for (size_t u = u0; u < u1; ++u) {
    const uint32_t instance = labels.instance[begin + u];
    if (instance == 0) continue;
    const float z = keep_depth && !keep_depth[begin + u] ? 0.0f : labels.depth_mm[begin + u];
    const auto p = predict_object_coordinates(static_cast<int>(u), v, z, geometry.camera,
                                              geometry.cam_from_obj[instance - 1]);
    for (size_t axis = 0; axis < 3; ++axis) expected[axis][u] = float_bits(p[axis]);
  }
}

/// Versions 2, 3 and 4 (`format`, label_file.h); versions 3 and 4 code the depth map as 0 where
/// depth_region[i] is 0; version 4 predicts the object coordinates with `geometry`. Every map is
/// 0 outside `extent` (when known), whose pixels are coded without being looked at.
std::string encode_compact_label_exr(const LabelImage& labels, const LabelExtent& extent,
                                     LabelFormat format, LabelCompression compression,
                                     const std::vector<uint8_t>& depth_region,
                                     const LabelGeometry& geometry) {
  const int width = labels.width, height = labels.height;
  const bool predicted = format == LabelFormat::kPredicted;
  // Name order: depth.dhi, depth.dlo, instance, obj.X.dhi, ..., obj.Z.dlo, region.
  const auto& names = coded_channel_names();
  std::vector<HeaderChannel> channels{{names[0][0].c_str(), Imf::HALF},
                                      {names[0][1].c_str(), Imf::HALF},
                                      {kCompactUintMaps[0], Imf::UINT}};
  for (size_t m = 1; m < kCodedMaps.size(); ++m) {
    channels.push_back({names[m][0].c_str(), Imf::HALF});
    channels.push_back({names[m][1].c_str(), Imf::HALF});
  }
  channels.push_back({kCompactUintMaps[1], Imf::UINT});
  const auto floats = coded_maps(labels);
  std::string file;
  ByteWriter out(file);
  write_header(out, channels, width, height, static_cast<int>(format),
               predicted ? &geometry : nullptr);
  const uint8_t* keep_depth = stores_silhouette_depth(format) ? depth_region.data() : nullptr;
  const size_t w = static_cast<size_t>(width);
  const size_t line_bytes = w * (2 * 2 * kCodedMaps.size() + 4 * kCompactUintMaps.size());
  return assemble_file(std::move(file), height, [&](int y0, int y1, std::string& data) {
    thread_local std::vector<uint8_t> bytes;
    thread_local std::vector<uint32_t> codes;                    // one coded row
    thread_local std::array<std::vector<uint32_t>, 3> expected;  // version 4's predicted bits
    bytes.resize(line_bytes * static_cast<size_t>(y1 - y0));
    codes.resize(w);
    uint8_t* at = bytes.data();
    // `codes` as two channel rows: the high halves, then the low halves.
    auto put_codes = [&] {
      uint16_t* hi = reinterpret_cast<uint16_t*>(at);
      uint16_t* lo = hi + w;
      for (size_t u = 0; u < w; ++u) {
        hi[u] = static_cast<uint16_t>(codes[u] >> 16);
        lo[u] = static_cast<uint16_t>(codes[u] & 0xFFFFu);
      }
      at += 4 * w;
    };
    // The row's pixels that may be non-zero: [u0, u1).
    size_t u0 = 0, u1 = w;
    // The differences of the row's bit patterns along the row (zigzag-coded in version 4);
    // where `keep` is given, its zeros code the value 0. Before u0 and after u1 every difference
    // is 0; at u1 the last value returns to 0.
    auto code_row_differences = [&](const float* row, const uint8_t* keep) {
      const size_t last = std::min(u1 + 1, w);
      std::fill(codes.begin(), codes.begin() + static_cast<std::ptrdiff_t>(u0), 0u);
      std::fill(codes.begin() + static_cast<std::ptrdiff_t>(last), codes.end(), 0u);
      uint32_t before = 0;
      for (size_t u = u0; u < last; ++u) {
        const uint32_t bits = keep && !keep[u] ? 0u : float_bits(row[u]);
        const uint32_t d = bits - before;
        before = bits;
        codes[u] = predicted ? zigzag(d) : d;
      }
    };
    auto put_uint = [&](const std::vector<uint32_t>& map, size_t y) {
      std::memcpy(at, map.data() + y * w, 4 * w);
      at += 4 * w;
    };
    for (int y = y0; y < y1; ++y) {
      const size_t row = static_cast<size_t>(y);
      if (extent.known()) {
        u0 = static_cast<size_t>(extent.begin[row]);
        u1 = static_cast<size_t>(extent.end[row]);
      }
      code_row_differences(floats[0] + row * w, keep_depth ? keep_depth + row * w : nullptr);
      put_codes();
      put_uint(labels.instance, row);
      if (predicted) {
        predict_row(labels, keep_depth, geometry, y, u0, u1, expected);
        for (size_t axis = 0; axis < 3; ++axis) {
          const float* obj = floats[1 + axis] + row * w;
          std::fill(codes.begin(), codes.end(), 0u);  // 0 - 0 outside [u0, u1)
          for (size_t u = u0; u < u1; ++u) {
            codes[u] = zigzag(float_bits(obj[u]) - expected[axis][u]);
          }
          put_codes();
        }
      } else {
        for (size_t m = 1; m < kCodedMaps.size(); ++m) {
          code_row_differences(floats[m] + row * w, nullptr);
          put_codes();
        }
      }
      put_uint(labels.region, row);
    }
    zip_chunk_of_bytes(bytes.data(), bytes.size(), compression, data);
  });
}

}  // namespace

void LabelImage::resize(int w, int h, bool residuals) {
  RDPN_CHECK(w >= 0 && h >= 0) << "label image of " << w << " x " << h;
  width = w;
  height = h;
  const size_t n = pixel_count();
  instance.assign(n, 0);
  region.assign(n, 0);
  for (std::vector<float>* map : {&depth_mm, &obj_x, &obj_y, &obj_z}) map->assign(n, 0.0f);
  for (std::vector<float>* map : {&res_x, &res_y, &res_z}) {
    if (residuals) {
      map->assign(n, 0.0f);
    } else {
      map->clear();
    }
  }
}

bool LabelImage::has_size(int w, int h) const {
  if (width != w || height != h || w < 0 || h < 0) return false;
  const size_t n = pixel_count();
  for (const auto* map : {&instance, &region}) {
    if (map->size() != n) return false;
  }
  for (const auto* map : {&depth_mm, &obj_x, &obj_y, &obj_z}) {
    if (map->size() != n) return false;
  }
  const bool residuals = res_x.size() == n && res_y.size() == n && res_z.size() == n;
  return residuals || (res_x.empty() && res_y.empty() && res_z.empty());
}

LabelFormat parse_label_format(int version, const std::string& where) {
  if (version == 1) return LabelFormat::kPlain;
  if (version == 2) return LabelFormat::kCompact;
  if (version == 3) return LabelFormat::kCompactSilhouetteDepth;
  if (version == 4) return LabelFormat::kPredicted;
  throw_input_error(where, "label version",
                    "1 (plain), 2 (compact), 3 (compact, depth inside the silhouettes) or 4 "
                    "(version 3 with predicted object coordinates)",
                    std::to_string(version));
}

LabelGeometry label_geometry(const Intrinsics& camera, const std::vector<GtInstance>& instances) {
  LabelGeometry geometry{camera, {}};
  geometry.cam_from_obj.reserve(instances.size());
  for (const GtInstance& instance : instances)
    geometry.cam_from_obj.push_back(instance.cam_from_obj);
  return geometry;
}

bool stores_silhouette_depth(LabelFormat format) {
  return format == LabelFormat::kCompactSilhouetteDepth || format == LabelFormat::kPredicted;
}

std::array<float, 3> predict_object_coordinates(int u, int v, float z_mm, const Intrinsics& camera,
                                                const Pose& cam_from_obj) {
  // Plain double arithmetic in the documented order (no FMA contraction: render/CMakeLists.txt).
  const double z = z_mm;
  const double x = (static_cast<double>(u) - camera.cx) / camera.fx * z;
  const double y = (static_cast<double>(v) - camera.cy) / camera.fy * z;
  const Eigen::Vector3d& t = cam_from_obj.t_mm;
  const double qx = x - t.x(), qy = y - t.y(), qz = z - t.z();
  const Eigen::Matrix3d& R = cam_from_obj.R;
  std::array<float, 3> obj{};
  for (int k = 0; k < 3; ++k) {
    const double sum = R(0, k) * qx + R(1, k) * qy;
    obj[k] = static_cast<float>(sum + R(2, k) * qz);
  }
  return obj;
}

LabelCompression parse_label_compression(const std::string& text, const std::string& where) {
  if (text == "fast") return LabelCompression::kFast;
  if (text == "small") return LabelCompression::kSmall;
  throw_input_error(where, "", "fast or small", "'" + text + "'");
}

const char* to_string(LabelCompression compression) {
  return compression == LabelCompression::kSmall ? "small" : "fast";
}

void write_label_exr(const fs::path& file, const LabelImage& labels, const LabelExtent& extent,
                     LabelFormat format, LabelCompression compression,
                     const std::vector<uint8_t>& depth_region, const LabelGeometry& geometry) {
  check_sizes(labels, format);
  check_extent(labels, extent);
  RDPN_CHECK(!stores_silhouette_depth(format) || depth_region.size() == labels.pixel_count())
      << "version " << static_cast<int>(format) << " needs the depth region of all "
      << labels.pixel_count() << " pixels, got " << depth_region.size();
  if (format == LabelFormat::kPredicted) {
    const uint32_t largest = *std::max_element(labels.instance.begin(), labels.instance.end());
    RDPN_CHECK(largest <= geometry.cam_from_obj.size())
        << "version 4 needs the pose of instance " << largest << ", got "
        << geometry.cam_from_obj.size() << " poses";
    RDPN_CHECK(geometry.camera.fx != 0 && geometry.camera.fy != 0)
        << "version 4 needs the camera (fx = " << geometry.camera.fx
        << ", fy = " << geometry.camera.fy << ")";
  }
  write_file_atomic(file, format == LabelFormat::kPlain
                              ? encode_plain_label_exr(labels, extent)
                              : encode_compact_label_exr(labels, extent, format, compression,
                                                         depth_region, geometry));
}

namespace {

/// The version the header names (1 without the attribute); throws for any other value.
LabelFormat format_of(const Imf::Header& header, const std::string& where) {
  const auto* attribute = header.findTypedAttribute<Imf::IntAttribute>(kVersionAttribute);
  if (!attribute) {
    if (header.find(kVersionAttribute) != header.end()) {
      throw_input_error(where, kVersionAttribute, "an int attribute", "another type");
    }
    return LabelFormat::kPlain;
  }
  const int version = attribute->value();
  if (version < 2 || version > 4) {
    throw_input_error(where, kVersionAttribute, "1 (no attribute), 2, 3 or 4",
                      std::to_string(version));
  }
  return static_cast<LabelFormat>(version);
}

void check_channel(const Imf::ChannelList& channels, const std::string& where, const char* name,
                   Imf::PixelType type) {
  const Imf::Channel* channel = channels.findChannel(name);
  if (!channel) {
    throw_input_error(where, std::string("channel \"") + name + "\"",
                      std::string("a ") + type_name(type) + " channel", "missing");
  }
  if (channel->type != type) {
    throw_input_error(where, std::string("channel \"") + name + "\"",
                      std::string("pixel type ") + type_name(type), type_name(channel->type));
  }
  if (channel->xSampling != 1 || channel->ySampling != 1) {
    throw_input_error(
        where, std::string("channel \"") + name + "\"", "sampling 1 x 1",
        std::to_string(channel->xSampling) + " x " + std::to_string(channel->ySampling));
  }
}

/// Version 4's camera (rdpnCameraK): K's focal lengths and principal point; throws naming the
/// attribute when it is missing, of another type or has no focal lengths.
Intrinsics camera_of(const Imf::Header& header, const std::string& where) {
  const auto* attribute = header.findTypedAttribute<Imf::M33dAttribute>(kCameraAttribute);
  if (!attribute) {
    throw_input_error(where, kCameraAttribute, "an m33d attribute (version 4's camera matrix)",
                      header.find(kCameraAttribute) != header.end() ? "another type" : "none");
  }
  const Imath::M33d& K = attribute->value();
  Intrinsics camera;
  camera.fx = K[0][0];
  camera.cx = K[0][2];
  camera.fy = K[1][1];
  camera.cy = K[1][2];
  if (!(camera.fx != 0 && camera.fy != 0)) {
    throw_input_error(where, kCameraAttribute, "non-zero focal lengths",
                      "fx = " + std::to_string(camera.fx) + ", fy = " + std::to_string(camera.fy));
  }
  return camera;
}

/// Version 4's pose of `instance` (rdpnPose.<instance>); throws naming the attribute and the
/// pixel that shows the instance when it is missing or of another type.
Pose pose_of(const Imf::Header& header, uint32_t instance, size_t u, size_t v,
             const std::string& where) {
  const std::string name = pose_attribute(instance);
  const auto* attribute = header.findTypedAttribute<Imf::M44dAttribute>(name);
  if (!attribute) {
    throw_input_error(where, name,
                      "an m44d attribute (the pose of instance " + std::to_string(instance) +
                          ", shown at pixel (" + std::to_string(u) + ", " + std::to_string(v) +
                          "))",
                      header.find(name) != header.end() ? "another type" : "none");
  }
  const Imath::M44d& M = attribute->value();
  Pose pose;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) pose.R(r, c) = M[r][c];
    pose.t_mm[r] = M[r][3];
  }
  return pose;
}

/// Version 4's object coordinates: the stored codes (in obj_x/y/z's bits) unzigzagged plus the
/// prediction from the decoded depth, the camera and each instance's pose.
void add_predictions(const Imf::Header& header, const std::string& where, LabelImage& labels) {
  const Intrinsics camera = camera_of(header, where);
  std::map<uint32_t, Pose> poses;
  uint32_t cached_instance = 0;
  const Pose* pose = nullptr;
  const size_t w = static_cast<size_t>(labels.width), h = static_cast<size_t>(labels.height);
  float* const obj[] = {labels.obj_x.data(), labels.obj_y.data(), labels.obj_z.data()};
  for (size_t v = 0, i = 0; v < h; ++v) {
    for (size_t u = 0; u < w; ++u, ++i) {
      const uint32_t instance = labels.instance[i];
      std::array<float, 3> p{};
      if (instance != 0) {
        if (instance != cached_instance) {
          auto found = poses.find(instance);
          if (found == poses.end())
            found = poses.emplace(instance, pose_of(header, instance, u, v, where)).first;
          pose = &found->second;
          cached_instance = instance;
        }
        p = predict_object_coordinates(static_cast<int>(u), static_cast<int>(v), labels.depth_mm[i],
                                       camera, *pose);
      }
      for (size_t axis = 0; axis < 3; ++axis) {
        const uint32_t bits = unzigzag(float_bits(obj[axis][i])) + float_bits(p[axis]);
        std::memcpy(obj[axis] + i, &bits, 4);
      }
    }
  }
}

/// The compact versions' pixels: the uint maps as they are, the coded float maps as 32-bit
/// codes (high and low halves joined), then decoded: the depth (and, before version 4, the
/// object coordinates) summed back along its rows, version 4's object coordinates predicted.
void read_compact_pixels(Imf::InputFile& in, const Imath::Box2i& window, LabelFormat format,
                         const std::string& where, LabelImage& labels) {
  const size_t w = static_cast<size_t>(labels.width), n = labels.pixel_count();
  const auto& names = coded_channel_names();
  std::vector<std::vector<uint16_t>> halves(2 * kCodedMaps.size(), std::vector<uint16_t>(n));
  Imf::FrameBuffer buffer;
  for (size_t m = 0; m < kCodedMaps.size(); ++m) {
    for (size_t part = 0; part < 2; ++part) {
      buffer.insert(
          names[m][part],
          Imf::Slice(Imf::HALF, reinterpret_cast<char*>(halves[2 * m + part].data()), 2, 2 * w));
    }
  }
  buffer.insert(kCompactUintMaps[0],
                Imf::Slice(Imf::UINT, reinterpret_cast<char*>(labels.instance.data()), 4, 4 * w));
  buffer.insert(kCompactUintMaps[1],
                Imf::Slice(Imf::UINT, reinterpret_cast<char*>(labels.region.data()), 4, 4 * w));
  in.setFrameBuffer(buffer);
  in.readPixels(window.min.y, window.max.y);
  const bool predicted = format == LabelFormat::kPredicted;
  float* const maps[] = {labels.depth_mm.data(), labels.obj_x.data(), labels.obj_y.data(),
                         labels.obj_z.data()};
  for (size_t m = 0; m < kCodedMaps.size(); ++m) {
    const uint16_t* hi = halves[2 * m].data();
    const uint16_t* lo = halves[2 * m + 1].data();
    const bool summed = m == 0 || !predicted;
    for (size_t row = 0; row < n; row += w) {
      uint32_t bits = 0;
      for (size_t i = row; i < row + w; ++i) {
        const uint32_t code = (static_cast<uint32_t>(hi[i]) << 16) | lo[i];
        if (!summed) {
          bits = code;  // add_predictions() decodes it
        } else {
          bits += predicted ? unzigzag(code) : code;
        }
        std::memcpy(maps[m] + i, &bits, 4);
      }
    }
  }
  if (predicted) add_predictions(in.header(), where, labels);
}

/// The compact versions' residual maps: obj - anchor[region - 1] of each labelled pixel's object,
/// in float (what the label pass computes and version 1 stores); 0 where instance is 0, NaN where
/// the instance has no anchors or the region is not one of them (what `verify` reports).
void derive_residuals(LabelImage& labels, const InstanceAnchors& anchors) {
  const size_t n = labels.pixel_count();
  for (auto* map : {&labels.res_x, &labels.res_y, &labels.res_z}) map->assign(n, 0.0f);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  uint32_t cached_instance = 0;
  const AnchorSet* set = nullptr;
  for (size_t i = 0; i < n; ++i) {
    const uint32_t instance = labels.instance[i];
    if (instance == 0) continue;
    if (instance != cached_instance) {
      set = anchors(instance);
      cached_instance = instance;
    }
    const uint32_t region = labels.region[i];
    if (!set || region == 0 || region > static_cast<uint32_t>(set->size())) {
      labels.res_x[i] = labels.res_y[i] = labels.res_z[i] = nan;
      continue;
    }
    const Eigen::Vector3f obj(labels.obj_x[i], labels.obj_y[i], labels.obj_z[i]);
    const Eigen::Vector3f residual = obj - (*set)[static_cast<int>(region) - 1];
    labels.res_x[i] = residual.x();
    labels.res_y[i] = residual.y();
    labels.res_z[i] = residual.z();
  }
}

}  // namespace

LabelImage read_label_exr(const fs::path& file, const InstanceAnchors& anchors) {
  return read_label_exr(file, -1, -1, anchors);
}

LabelFormat label_file_format(const fs::path& file) {
  const std::string where = file.string();
  check_exr_attribute_sizes(file);
  try {
    Imf::InputFile in(file.c_str());
    return format_of(in.header(), where);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& exception) {
    throw_input_error(where, "", "a readable OpenEXR label file", exception.what());
  }
}

LabelImage read_label_exr(const fs::path& file, int expected_width, int expected_height,
                          const InstanceAnchors& anchors) {
  const std::string where = file.string();
  std::error_code error;
  if (!fs::is_regular_file(file, error)) {
    throw_input_error(where, "", "a label file (OpenEXR)",
                      fs::exists(file, error) ? "not a regular file" : "no such file");
  }
  check_exr_attribute_sizes(file);
  LabelImage labels;
  try {
    Imf::InputFile in(file.c_str());
    const Imf::Header& header = in.header();
    const Imath::Box2i& data = header.dataWindow();
    const Imath::Box2i& display = header.displayWindow();
    const int width = data.max.x - data.min.x + 1;
    const int height = data.max.y - data.min.y + 1;
    if (data.min.x != 0 || data.min.y != 0 || data != display) {
      throw_input_error(
          where, "dataWindow", "a data window equal to the display window, starting at (0, 0)",
          "(" + std::to_string(data.min.x) + ", " + std::to_string(data.min.y) + ") - (" +
              std::to_string(data.max.x) + ", " + std::to_string(data.max.y) + ")");
    }
    if (static_cast<int64_t>(width) * height > (int64_t{1} << 28)) {
      throw_input_error(where, "dataWindow", "at most 2^28 pixels",
                        std::to_string(width) + " x " + std::to_string(height));
    }
    if ((expected_width >= 0 && width != expected_width) ||
        (expected_height >= 0 && height != expected_height)) {
      throw_input_error(where, "size",
                        std::to_string(expected_width) + " x " + std::to_string(expected_height),
                        std::to_string(width) + " x " + std::to_string(height));
    }
    const LabelFormat format = format_of(header, where);
    const Imf::ChannelList& channels = header.channels();
    if (format == LabelFormat::kPlain) {
      for (const ChannelSpec& spec : kChannels)
        check_channel(channels, where, spec.name, spec.type);
    } else {
      for (const auto& pair : coded_channel_names()) {
        for (const std::string& name : pair)
          check_channel(channels, where, name.c_str(), Imf::HALF);
      }
      for (const char* name : kCompactUintMaps) check_channel(channels, where, name, Imf::UINT);
    }
    if (!in.isComplete()) {
      throw_input_error(where, "", "a complete OpenEXR file", "missing scan lines (truncated?)");
    }
    // The compact versions store no residuals: derived below with anchors, empty without.
    labels.resize(width, height, format == LabelFormat::kPlain);
    if (format == LabelFormat::kPlain) {
      std::array<char*, kChannels.size()> bases{};
      for (size_t i = 0; i < kChannels.size(); ++i) bases[i] = channel_data(labels, i);
      in.setFrameBuffer(frame_buffer(bases.data(), width));
      in.readPixels(data.min.y, data.max.y);
    } else {
      read_compact_pixels(in, data, format, where, labels);
      if (anchors) derive_residuals(labels, anchors);
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& exception) {
    throw_input_error(where, "", "a readable OpenEXR label file", exception.what());
  }
  return labels;
}

}  // namespace rdpn
