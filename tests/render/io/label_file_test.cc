#include "render/io/label_file.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <random>
#include <string>

#include "render/util/atomic_file.h"
#include "render/util/error.h"
#include "tests/render/error_of.h"
#include "tests/render/test_paths.h"

// The OpenEXR headers need their own include folders (the OpenEXR::OpenEXR target's); when the
// test target has them, the file is also checked with a plain Imf::InputFile.
#if __has_include(<ImfInputFile.h>) && __has_include(<ImathBox.h>)
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfMatrixAttribute.h>
#define RDPN_TEST_HAVE_IMF 1
#endif

namespace rdpn {
namespace {
namespace fs = std::filesystem;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

/// A label image with every kind of value: a disc of instance 1, a box of instance 2, random
/// floats including negative zero, tiny, huge and negative values, uints up to 2^32 - 1.
LabelImage sample_labels(int width, int height, unsigned seed) {
  LabelImage labels;
  labels.resize(width, height);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coordinate(-150.0f, 150.0f);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const size_t i = static_cast<size_t>(v) * width + u;
      const bool disc = (u - width / 3) * (u - width / 3) + (v - height / 2) * (v - height / 2) <
                        (height / 4) * (height / 4);
      const bool box = u > width / 2 && u < width - 5 && v > 3 && v < height / 2;
      if (!disc && !box) continue;
      labels.instance[i] = disc ? 1 : 2;
      labels.depth_mm[i] = 800.0f + coordinate(rng);
      labels.obj_x[i] = coordinate(rng);
      labels.obj_y[i] = coordinate(rng);
      labels.obj_z[i] = coordinate(rng);
      labels.region[i] = 1 + static_cast<uint32_t>(rng() % 32);
      labels.res_x[i] = coordinate(rng) / 10;
      labels.res_y[i] = coordinate(rng) / 10;
      labels.res_z[i] = coordinate(rng) / 10;
    }
  }
  labels.obj_x[0] = -0.0f;
  labels.obj_y[0] = std::numeric_limits<float>::denorm_min();
  labels.obj_z[0] = std::numeric_limits<float>::max();
  labels.res_x[0] = -std::numeric_limits<float>::max();
  const size_t second = labels.instance.size() > 1 ? 1 : 0;  // a 1 x 1 image has one pixel
  labels.instance[second] = std::numeric_limits<uint32_t>::max();
  labels.region[second] = 0x80000001u;
  return labels;
}

template <typename T>
bool bitwise_equal(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

void expect_equal_labels(const LabelImage& a, const LabelImage& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_TRUE(bitwise_equal(a.instance, b.instance));
  EXPECT_TRUE(bitwise_equal(a.depth_mm, b.depth_mm));
  EXPECT_TRUE(bitwise_equal(a.obj_x, b.obj_x));
  EXPECT_TRUE(bitwise_equal(a.obj_y, b.obj_y));
  EXPECT_TRUE(bitwise_equal(a.obj_z, b.obj_z));
  EXPECT_TRUE(bitwise_equal(a.region, b.region));
  EXPECT_TRUE(bitwise_equal(a.res_x, b.res_x));
  EXPECT_TRUE(bitwise_equal(a.res_y, b.res_y));
  EXPECT_TRUE(bitwise_equal(a.res_z, b.res_z));
}

// --- a reader of the OpenEXR header, independent of the OpenEXR library -------------------

struct ExrHeader {
  std::map<std::string, std::string> attribute_types;  // name -> type name
  std::map<std::string, int> channel_types;            // name -> 0 UINT, 1 HALF, 2 FLOAT
  int compression = -1;                                // 3 = ZIP_COMPRESSION
  int line_order = -1;                                 // 0 = INCREASING_Y
  int version_flags = -1;                              // bit 9 (0x200) = tiled
  size_t channels_offset = 0;                          // where the channel list starts
};

int32_t read_int32(const std::string& bytes, size_t at) {
  int32_t value = 0;
  std::memcpy(&value, bytes.data() + at, 4);  // little-endian, as the files and this machine
  return value;
}

/// Parses the header of a single-part scanline EXR (openexr.com's file layout).
ExrHeader parse_exr_header(const std::string& bytes) {
  ExrHeader header;
  EXPECT_GE(bytes.size(), 8u);
  EXPECT_EQ(read_int32(bytes, 0), 20000630);  // magic number
  header.version_flags = read_int32(bytes, 4) & ~0xff;
  EXPECT_EQ(read_int32(bytes, 4) & 0xff, 2);
  size_t at = 8;
  auto read_string = [&](size_t& position) {
    const std::string s(bytes.c_str() + position);
    position += s.size() + 1;
    return s;
  };
  while (at < bytes.size() && bytes[at] != '\0') {
    const std::string name = read_string(at);
    const std::string type = read_string(at);
    const int32_t size = read_int32(bytes, at);
    at += 4;
    header.attribute_types[name] = type;
    if (name == "channels") {
      header.channels_offset = at;
      size_t c = at;
      while (bytes[c] != '\0') {
        const std::string channel = read_string(c);
        header.channel_types[channel] = read_int32(bytes, c);
        c += 16;  // pixel type, pLinear + 3 reserved, xSampling, ySampling
      }
    } else if (name == "compression") {
      header.compression = static_cast<unsigned char>(bytes[at]);
    } else if (name == "lineOrder") {
      header.line_order = static_cast<unsigned char>(bytes[at]);
    }
    at += static_cast<size_t>(size);
  }
  return header;
}

// --- tests ---------------------------------------------------------------------------------

TEST(LabelFileImage, ResizeZeroFills) {
  LabelImage labels = sample_labels(8, 6, 1);
  labels.resize(5, 4);
  EXPECT_EQ(labels.pixel_count(), 20u);
  for (const auto* map : {&labels.instance, &labels.region}) {
    EXPECT_EQ(*map, std::vector<uint32_t>(20, 0));
  }
  for (const auto* map : {&labels.depth_mm, &labels.obj_x, &labels.obj_y, &labels.obj_z,
                          &labels.res_x, &labels.res_y, &labels.res_z}) {
    EXPECT_EQ(*map, std::vector<float>(20, 0.0f));
  }
}

TEST(LabelFileRoundTrip, IsBitExact) {
  const fs::path file = test::fresh_temp_dir() / "000003.exr";
  const LabelImage labels = sample_labels(64, 48, 3);
  write_label_exr(file, labels);
  EXPECT_FALSE(fs::exists(temporary_path_for(file)));
  expect_equal_labels(read_label_exr(file), labels);
  expect_equal_labels(read_label_exr(file, 64, 48), labels);
}

TEST(LabelFileRoundTrip, OddSizesAndOnePixel) {
  const fs::path dir = test::fresh_temp_dir();
  for (const auto& [w, h] : {std::pair{1, 1}, std::pair{3, 7}, std::pair{641, 2}}) {
    const LabelImage labels = sample_labels(w, h, 5);
    write_label_exr(dir / "l.exr", labels);
    expect_equal_labels(read_label_exr(dir / "l.exr"), labels);
  }
}

TEST(LabelFileFormat, HeaderHasTheDocumentedChannelsAndNoTimeStamps) {
  const fs::path file = test::fresh_temp_dir() / "000000.exr";
  write_label_exr(file, sample_labels(32, 24, 4));
  const ExrHeader header = parse_exr_header(read_file(file));
  const std::map<std::string, int> expected_channels{
      {"instance", 0}, {"depth", 2},      {"obj.X", 2},      {"obj.Y", 2},     {"obj.Z", 2},
      {"region", 0},   {"residual.X", 2}, {"residual.Y", 2}, {"residual.Z", 2}};
  EXPECT_EQ(header.channel_types, expected_channels);
  EXPECT_EQ(header.compression, 3);  // ZIP_COMPRESSION
  EXPECT_EQ(header.line_order, 0);   // INCREASING_Y
  EXPECT_EQ(header.version_flags & 0x200, 0) << "scanline, not tiled";
  // Only the attributes every EXR must have: nothing that changes from run to run (capDate,
  // utcOffset, owner, ...).
  std::vector<std::string> names;
  for (const auto& item : header.attribute_types) names.push_back(item.first);
  EXPECT_EQ(names, (std::vector<std::string>{"channels", "compression", "dataWindow",
                                             "displayWindow", "lineOrder", "pixelAspectRatio",
                                             "screenWindowCenter", "screenWindowWidth"}));
}

#ifdef RDPN_TEST_HAVE_IMF
TEST(LabelFileFormat, PlainImfInputFileReadsTheChannels) {
  const fs::path file = test::fresh_temp_dir() / "000001.exr";
  const LabelImage labels = sample_labels(40, 30, 6);
  write_label_exr(file, labels);
  Imf::InputFile in(file.c_str());
  const Imf::Header& header = in.header();
  EXPECT_EQ(header.compression(), Imf::ZIP_COMPRESSION);
  EXPECT_EQ(header.lineOrder(), Imf::INCREASING_Y);
  EXPECT_EQ(header.dataWindow().max.x, 39);
  EXPECT_EQ(header.dataWindow().max.y, 29);
  const std::map<std::string, Imf::PixelType> expected{
      {"instance", Imf::UINT},    {"depth", Imf::FLOAT},      {"obj.X", Imf::FLOAT},
      {"obj.Y", Imf::FLOAT},      {"obj.Z", Imf::FLOAT},      {"region", Imf::UINT},
      {"residual.X", Imf::FLOAT}, {"residual.Y", Imf::FLOAT}, {"residual.Z", Imf::FLOAT}};
  std::map<std::string, Imf::PixelType> found;
  for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
    found[it.name()] = it.channel().type;
  }
  EXPECT_EQ(found, expected);
  std::vector<uint32_t> instance(labels.pixel_count());
  std::vector<float> obj_y(labels.pixel_count());
  Imf::FrameBuffer buffer;
  buffer.insert("instance",
                Imf::Slice(Imf::UINT, reinterpret_cast<char*>(instance.data()), 4, 4 * 40));
  buffer.insert("obj.Y", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(obj_y.data()), 4, 4 * 40));
  in.setFrameBuffer(buffer);
  in.readPixels(0, 29);
  EXPECT_TRUE(bitwise_equal(instance, labels.instance));
  EXPECT_TRUE(bitwise_equal(obj_y, labels.obj_y));
}
#endif

TEST(LabelFileFormat, IdenticalInputGivesIdenticalBytes) {
  const fs::path dir = test::fresh_temp_dir();
  const LabelImage labels = sample_labels(128, 96, 8);
  write_label_exr(dir / "a.exr", labels);
  write_label_exr(dir / "b.exr", sample_labels(128, 96, 8));
  const std::string first = read_file(dir / "a.exr");
  EXPECT_EQ(first, read_file(dir / "b.exr"));
  write_label_exr(dir / "a.exr", labels);  // overwrite in place
  EXPECT_EQ(first, read_file(dir / "a.exr"));
  write_label_exr(dir / "c.exr", sample_labels(128, 96, 9));
  EXPECT_NE(first, read_file(dir / "c.exr"));
}

TEST(LabelFileFormat, ExtentGivesTheSameBytes) {
  // Labels inside a ragged extent (rows of different spans, empty rows, full rows, a last chunk
  // of fewer than 16 rows), with zeros inside the extent too: the file does not depend on it.
  const fs::path dir = test::fresh_temp_dir();
  for (const auto& [w, h] : {std::pair{64, 50}, std::pair{37, 17}, std::pair{2, 1}}) {
    LabelImage labels = sample_labels(w, h, 12);
    LabelExtent extent;
    extent.begin.assign(h, 0);
    extent.end.assign(h, 0);
    for (int v = 0; v < h; ++v) {
      if (v % 7 == 3) continue;  // empty row
      extent.begin[v] = v % 5 == 0 ? 0 : (v * 3) % (w / 2 + 1);
      extent.end[v] = v % 4 == 0 ? w : std::max(extent.begin[v], w - (v % (w / 2 + 1)));
    }
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        if (u >= extent.begin[v] && u < extent.end[v]) continue;
        const size_t i = static_cast<size_t>(v) * w + u;
        labels.instance[i] = labels.region[i] = 0;
        for (auto* map : {&labels.depth_mm, &labels.obj_x, &labels.obj_y, &labels.obj_z,
                          &labels.res_x, &labels.res_y, &labels.res_z}) {
          (*map)[i] = 0.0f;
        }
      }
    }
    write_label_exr(dir / "plain.exr", labels);
    write_label_exr(dir / "extent.exr", labels, extent);
    EXPECT_EQ(read_file(dir / "extent.exr"), read_file(dir / "plain.exr")) << w << " x " << h;
    expect_equal_labels(read_label_exr(dir / "extent.exr"), labels);
    // All zero: the chunks of background.
    LabelImage zero;
    zero.resize(w, h);
    write_label_exr(dir / "plain.exr", zero);
    write_label_exr(dir / "extent.exr", zero, extent);
    EXPECT_EQ(read_file(dir / "extent.exr"), read_file(dir / "plain.exr")) << w << " x " << h;
  }
}

TEST(LabelFileErrors, MissingFile) {
  const fs::path file = test::fresh_temp_dir() / "absent.exr";
  const std::string message = test::error_of([&] { read_label_exr(file); });
  EXPECT_TRUE(contains(message, file.string())) << message;
  EXPECT_TRUE(contains(message, "no such file")) << message;
}

TEST(LabelFileErrors, NotAnExrFile) {
  const fs::path file = test::fresh_temp_dir() / "text.exr";
  test::write_text(file, "this is not an OpenEXR image\n");
  const std::string message = test::error_of([&] { read_label_exr(file); });
  EXPECT_TRUE(contains(message, file.string())) << message;
  EXPECT_TRUE(contains(message, "OpenEXR")) << message;
}

// An attribute whose size claims more than the file holds is refused before OpenEXR allocates
// it (OpenEXR 3.1 allocates and zero-fills what an unknown attribute claims, up to 2 GB).
TEST(LabelFileErrors, AttributeSizeBeyondTheFileIsRefusedBeforeAllocation) {
  const fs::path file = test::fresh_temp_dir() / "huge_attribute.exr";
  write_label_exr(file, sample_labels(16, 12, 27), {}, LabelFormat::kCompact);
  std::string bytes = read_file(file);
  const std::string key = std::string("rdpnLabelVersion") + '\0' + "int" + '\0';
  const size_t at = bytes.find(key);
  ASSERT_NE(at, std::string::npos);
  bytes[at + 17 + 2] = 'x';  // type "inx": an attribute OpenEXR does not know, read as opaque
  const uint32_t claimed = 1u << 30;
  std::memcpy(&bytes[at + key.size()], &claimed, 4);
  test::write_text(file, bytes);
  const size_t rest = bytes.size() - (at + key.size() + 4);
  const std::string expected = file.string() +
                               ": header attribute \"rdpnLabelVersion\" (inx): expected a size of "
                               "at most " +
                               std::to_string(rest) +
                               " bytes (what the file holds after it), found 1073741824 bytes";
  EXPECT_EQ(test::error_of([&] { read_label_exr(file); }), expected);
  EXPECT_EQ(test::error_of([&] { label_file_format(file); }), expected);
  // A negative size too.
  const int32_t negative = -5;
  std::memcpy(&bytes[at + key.size()], &negative, 4);
  test::write_text(file, bytes);
  EXPECT_TRUE(contains(test::error_of([&] { read_label_exr(file); }), "found -5 bytes"));
}

// A header whose data window claims more pixels than deflate could expand the file into: refused
// before OpenEXR allocates its line buffers or the reader its maps (1,000,000 x 12 pixels of 24
// bytes from a file of a few KB), naming the window; a real file of the same size passes.
TEST(LabelFileErrors, DataWindowBeyondWhatTheFileCanHoldIsRefusedBeforeAllocation) {
  const fs::path file = test::fresh_temp_dir() / "wide.exr";
  write_label_exr(file, sample_labels(16, 12, 28), {}, LabelFormat::kCompact);
  std::string bytes = read_file(file);
  for (const char* window : {"dataWindow", "displayWindow"}) {
    const std::string key = std::string(window) + '\0' + "box2i" + '\0';
    const size_t at = bytes.find(key);
    ASSERT_NE(at, std::string::npos) << window;
    const int32_t max_x = 999999;  // box2i: min.x, min.y, max.x, max.y after the size
    std::memcpy(&bytes[at + key.size() + 4 + 8], &max_x, 4);
  }
  test::write_text(file, bytes);
  const std::string error = test::error_of([&] { read_label_exr(file); });
  EXPECT_TRUE(contains(error, file.string() + ": dataWindow: expected at most ")) << error;
  EXPECT_TRUE(contains(error, "pixels of 24 bytes for a file of " + std::to_string(bytes.size()) +
                                  " bytes (ZIP expands at most 1032:1), found 1000000 x 12"))
      << error;
  EXPECT_EQ(test::error_of([&] { label_file_format(file); }), error);
}

TEST(LabelFileErrors, TruncatedFile) {
  const fs::path file = test::fresh_temp_dir() / "cut.exr";
  write_label_exr(file, sample_labels(64, 48, 10));
  const std::string bytes = read_file(file);
  test::write_text(file, bytes.substr(0, bytes.size() / 2));
  const std::string message = test::error_of([&] { read_label_exr(file); });
  EXPECT_TRUE(contains(message, file.string())) << message;
}

/// Writes a label file and edits the channel list in place: `edit(bytes, offset of the channel
/// name)`.
fs::path edited_label_file(const std::string& channel,
                           const std::function<void(std::string&, size_t)>& edit) {
  const fs::path file = test::fresh_temp_dir() / "edited.exr";
  write_label_exr(file, sample_labels(16, 12, 11));
  std::string bytes = read_file(file);
  const ExrHeader header = parse_exr_header(bytes);
  const size_t at = bytes.find(std::string(channel) + '\0', header.channels_offset);
  EXPECT_NE(at, std::string::npos);
  edit(bytes, at);
  test::write_text(file, bytes);
  return file;
}

TEST(LabelFileErrors, WrongChannelType) {
  // "depth" stored as HALF (pixel type 1) instead of FLOAT.
  const fs::path file =
      edited_label_file("depth", [](std::string& bytes, size_t at) { bytes[at + 6] = 1; });
  EXPECT_EQ(test::error_of([&] { read_label_exr(file); }),
            file.string() + ": channel \"depth\": expected pixel type FLOAT, found HALF");
  // "region" stored as FLOAT instead of UINT.
  const fs::path file2 =
      edited_label_file("region", [](std::string& bytes, size_t at) { bytes[at + 7] = 2; });
  EXPECT_EQ(test::error_of([&] { read_label_exr(file2); }),
            file2.string() + ": channel \"region\": expected pixel type UINT, found FLOAT");
}

TEST(LabelFileErrors, MissingChannel) {
  // "obj.Y" renamed to "obj.W".
  const fs::path file =
      edited_label_file("obj.Y", [](std::string& bytes, size_t at) { bytes[at + 4] = 'W'; });
  EXPECT_EQ(test::error_of([&] { read_label_exr(file); }),
            file.string() + ": channel \"obj.Y\": expected a FLOAT channel, found missing");
}

TEST(LabelFileErrors, WrongSize) {
  const fs::path file = test::fresh_temp_dir() / "000004.exr";
  write_label_exr(file, sample_labels(16, 12, 12));
  EXPECT_EQ(test::error_of([&] { read_label_exr(file, 640, 480); }),
            file.string() + ": size: expected 640 x 480, found 16 x 12");
}

TEST(LabelFileErrors, UnwritableFolderLeavesNothing) {
  const fs::path dir = test::fresh_temp_dir();
  test::write_text(dir / "regular_file", "not a folder");
  const fs::path file = dir / "regular_file" / "000000.exr";
  const std::string message =
      test::error_of([&] { write_label_exr(file, sample_labels(8, 8, 1)); });
  EXPECT_TRUE(contains(message, file.string())) << message;
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(temporary_path_for(file)));

  // A missing folder: same error, nothing created.
  const fs::path missing = dir / "no_such_folder" / "000000.exr";
  EXPECT_TRUE(contains(test::error_of([&] { write_label_exr(missing, sample_labels(8, 8, 1)); }),
                       missing.string()));
  EXPECT_FALSE(fs::exists(dir / "no_such_folder"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(LabelFileErrors, MismatchedMapsAreAnInternalError) {
  LabelImage labels = sample_labels(8, 8, 1);
  labels.obj_z.pop_back();
  const fs::path file = test::fresh_temp_dir() / "bad.exr";
  EXPECT_THROW(write_label_exr(file, labels), InternalError);
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(temporary_path_for(file)));
}

// --- version 2 (compact) ------------------------------------------------------------------

/// Anchors of instance 1 and 2's objects (two different sets).
const AnchorSet& test_anchors(uint32_t instance) {
  static const AnchorSet first({{10, -20, 5}, {-40, 30, 0}, {0, 0, 60}, {90, 90, -90}});
  static const AnchorSet second({{1, 2, 3}, {-100, 0, 50}, {70, -60, 20}});
  return instance == 1 ? first : second;
}

const InstanceAnchors kTestAnchors = [](uint32_t instance) -> const AnchorSet* {
  return instance == 1 || instance == 2 ? &test_anchors(instance) : nullptr;
};

/// sample_labels with labels as the label pass makes them: region the nearest anchor of the
/// instance's object, residual obj - anchor in float; plus float values of every kind in depth
/// (a NaN with a payload, infinities, denormals, -0) and a plane's depth on the background.
LabelImage consistent_labels(int width, int height, unsigned seed) {
  LabelImage labels = sample_labels(width, height, seed);
  const size_t n = labels.pixel_count();
  for (size_t i = 0; i < n; ++i) {
    if (labels.instance[i] != 1 && labels.instance[i] != 2) {
      labels.instance[i] = 0;
      labels.region[i] = 0;
      labels.obj_x[i] = labels.obj_y[i] = labels.obj_z[i] = 0;
      labels.res_x[i] = labels.res_y[i] = labels.res_z[i] = 0;
      const float v = static_cast<float>(i / width), u = static_cast<float>(i % width);
      labels.depth_mm[i] = 1000.0f / (1.0f + 0.001f * v + 0.0003f * u);
      continue;
    }
    const AnchorSet& set = test_anchors(labels.instance[i]);
    const Eigen::Vector3f obj(labels.obj_x[i], labels.obj_y[i], labels.obj_z[i]);
    const int nearest = set.nearest(obj);
    const Eigen::Vector3f residual = obj - set[nearest];
    labels.region[i] = static_cast<uint32_t>(nearest) + 1;
    labels.res_x[i] = residual.x();
    labels.res_y[i] = residual.y();
    labels.res_z[i] = residual.z();
  }
  const float specials[] = {
      std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
      std::numeric_limits<float>::denorm_min(), -0.0f, std::numeric_limits<float>::max()};
  for (size_t k = 0; k < std::size(specials) && k < n; ++k) labels.depth_mm[k] = specials[k];
  uint32_t nan_bits = 0x7fc0abcdu;  // a quiet NaN with a payload
  std::memcpy(&labels.depth_mm[n - 1], &nan_bits, 4);
  return labels;
}

TEST(LabelFileCompact, RoundTripIsBitExactWithResidualsDerivedFromTheAnchors) {
  const fs::path dir = test::fresh_temp_dir();
  for (const auto& [w, h] :
       {std::pair{64, 48}, std::pair{1, 1}, std::pair{3, 7}, std::pair{641, 17}}) {
    const LabelImage labels = consistent_labels(w, h, 21);
    for (const LabelCompression compression : {LabelCompression::kFast, LabelCompression::kSmall}) {
      write_label_exr(dir / "l.exr", labels, {}, LabelFormat::kCompact, compression);
      EXPECT_EQ(label_file_format(dir / "l.exr"), LabelFormat::kCompact);
      expect_equal_labels(read_label_exr(dir / "l.exr", w, h, kTestAnchors), labels);
    }
    // Without anchors: every stored map, no residuals.
    const LabelImage bare = read_label_exr(dir / "l.exr");
    EXPECT_FALSE(bare.has_residuals());
    EXPECT_TRUE(bare.has_size(w, h));
    EXPECT_TRUE(bitwise_equal(bare.depth_mm, labels.depth_mm)) << w << " x " << h;
    EXPECT_TRUE(bitwise_equal(bare.obj_z, labels.obj_z));
    EXPECT_TRUE(bitwise_equal(bare.region, labels.region));
  }
}

TEST(LabelFileCompact, PlainFilesStillReadAndAnchorsChangeNothingThere) {
  const fs::path file = test::fresh_temp_dir() / "plain.exr";
  const LabelImage labels = consistent_labels(32, 24, 22);
  write_label_exr(file, labels, {}, LabelFormat::kPlain);
  EXPECT_EQ(label_file_format(file), LabelFormat::kPlain);
  expect_equal_labels(read_label_exr(file, kTestAnchors), labels);
}

TEST(LabelFileCompact, ResidualsAreNanWhereTheInstanceOrRegionHasNoAnchor) {
  const fs::path file = test::fresh_temp_dir() / "bad.exr";
  LabelImage labels = consistent_labels(16, 12, 23);
  size_t wrong_region = 0, unknown_instance = 0;
  for (size_t i = 0; i < labels.pixel_count(); ++i) {
    if (labels.instance[i] == 2 && !wrong_region) {
      wrong_region = i;
      labels.region[i] = 4;  // instance 2's object has 3 anchors
    } else if (labels.instance[i] == 1 && !unknown_instance) {
      unknown_instance = i;
      labels.instance[i] = 7;
    }
  }
  ASSERT_TRUE(wrong_region && unknown_instance);
  write_label_exr(file, labels, {}, LabelFormat::kCompact);
  const LabelImage read = read_label_exr(file, kTestAnchors);
  EXPECT_TRUE(std::isnan(read.res_x[wrong_region]) && std::isnan(read.res_z[wrong_region]));
  EXPECT_TRUE(std::isnan(read.res_y[unknown_instance]));
  size_t nans = 0;
  for (float r : read.res_x) nans += std::isnan(r);
  EXPECT_EQ(nans, 2u);
}

TEST(LabelFileCompact, HeaderNamesTheVersionAndTheCodedChannels) {
  const fs::path file = test::fresh_temp_dir() / "000000.exr";
  write_label_exr(file, consistent_labels(32, 24, 24), {}, LabelFormat::kCompact);
  const ExrHeader header = parse_exr_header(read_file(file));
  const std::map<std::string, int> expected_channels{
      {"depth.dhi", 1}, {"depth.dlo", 1}, {"instance", 0},  {"obj.X.dhi", 1}, {"obj.X.dlo", 1},
      {"obj.Y.dhi", 1}, {"obj.Y.dlo", 1}, {"obj.Z.dhi", 1}, {"obj.Z.dlo", 1}, {"region", 0}};
  EXPECT_EQ(header.channel_types, expected_channels);
  EXPECT_EQ(header.compression, 3);
  EXPECT_EQ(header.attribute_types.at("rdpnLabelVersion"), "int");
}

TEST(LabelFileCompact, UnknownVersionIsAnErrorNamingTheAttribute) {
  const fs::path file = test::fresh_temp_dir() / "v5.exr";
  write_label_exr(file, consistent_labels(16, 12, 25), {}, LabelFormat::kCompact);
  std::string bytes = read_file(file);
  const size_t at = bytes.find(std::string("rdpnLabelVersion") + '\0' + "int" + '\0');
  ASSERT_NE(at, std::string::npos);
  bytes[at + 17 + 4 + 4] = 5;  // name, type, size, then the value's low byte
  test::write_text(file, bytes);
  EXPECT_EQ(test::error_of([&] { read_label_exr(file); }),
            file.string() + ": rdpnLabelVersion: expected 1 (no attribute), 2, 3 or 4, found 5");
}

// --- version 3 (compact, depth inside the silhouettes) --------------------------------------

/// A depth region of `labels`: every labelled pixel, and a band of background columns
/// [width / 3, width / 2) (as where an object is hidden by a floor), nothing else.
std::vector<uint8_t> test_depth_region(const LabelImage& labels) {
  std::vector<uint8_t> region(labels.pixel_count(), 0);
  for (size_t i = 0; i < region.size(); ++i) {
    const int u = static_cast<int>(i % labels.width);
    region[i] = labels.instance[i] != 0 || (u >= labels.width / 3 && u < labels.width / 2);
  }
  return region;
}

TEST(LabelFileSilhouetteDepth, KeepsTheDepthInsideTheRegionBitForBitAndZeroOutside) {
  const fs::path dir = test::fresh_temp_dir();
  for (const auto& [w, h] : {std::pair{64, 48}, std::pair{1, 1}, std::pair{641, 17}}) {
    const LabelImage labels = consistent_labels(w, h, 31);
    const std::vector<uint8_t> region = test_depth_region(labels);
    for (const LabelCompression compression : {LabelCompression::kFast, LabelCompression::kSmall}) {
      write_label_exr(dir / "l.exr", labels, {}, LabelFormat::kCompactSilhouetteDepth, compression,
                      region);
      EXPECT_EQ(label_file_format(dir / "l.exr"), LabelFormat::kCompactSilhouetteDepth);
      const LabelImage read = read_label_exr(dir / "l.exr", w, h, kTestAnchors);
      LabelImage expected = labels;
      size_t dropped = 0;
      for (size_t i = 0; i < region.size(); ++i) {
        if (!region[i]) {
          dropped += expected.depth_mm[i] != 0.0f;
          expected.depth_mm[i] = 0.0f;
        }
      }
      expect_equal_labels(read, expected);
      if (w > 1) {
        EXPECT_GT(dropped, 0u) << "the test drops no depth at " << w << " x " << h;
      }
    }
  }
}

TEST(LabelFileSilhouetteDepth, IsSmallerThanVersionTwoWhereTheBackgroundHasDepth) {
  const fs::path dir = test::fresh_temp_dir();
  const LabelImage labels = consistent_labels(160, 120, 32);
  write_label_exr(dir / "v2.exr", labels, {}, LabelFormat::kCompact);
  write_label_exr(dir / "v3.exr", labels, {}, LabelFormat::kCompactSilhouetteDepth,
                  LabelCompression::kFast, test_depth_region(labels));
  EXPECT_LT(fs::file_size(dir / "v3.exr"), fs::file_size(dir / "v2.exr"));
}

TEST(LabelFileSilhouetteDepth, HeaderNamesVersionThreeAndTheRegionIsRequired) {
  const fs::path file = test::fresh_temp_dir() / "000000.exr";
  const LabelImage labels = consistent_labels(32, 24, 33);
  write_label_exr(file, labels, {}, LabelFormat::kCompactSilhouetteDepth, LabelCompression::kFast,
                  test_depth_region(labels));
  const std::string bytes = read_file(file);
  const size_t at = bytes.find(std::string("rdpnLabelVersion") + '\0' + "int" + '\0');
  ASSERT_NE(at, std::string::npos);
  EXPECT_EQ(bytes[at + 17 + 4 + 4], 3);
  const fs::path other = file.parent_path() / "no_region.exr";
  EXPECT_THROW(write_label_exr(other, labels, {}, LabelFormat::kCompactSilhouetteDepth),
               InternalError);
  EXPECT_FALSE(fs::exists(other));
  EXPECT_EQ(parse_label_format(3, "x"), LabelFormat::kCompactSilhouetteDepth);
  EXPECT_EQ(parse_label_format(4, "x"), LabelFormat::kPredicted);
  EXPECT_EQ(test::error_of([] { parse_label_format(5, "recipe.yaml: render.label_version"); }),
            "recipe.yaml: render.label_version: label version: expected 1 (plain), 2 (compact), 3 "
            "(compact, depth inside the silhouettes) or 4 (version 3 with predicted object "
            "coordinates), found 5");
}

// --- version 4 (object coordinates predicted from depth, camera and pose) -------------------

/// A camera and poses for instances 1 and 2 of consistent_labels (any geometry decodes exactly;
/// only the size depends on how well it predicts).
LabelGeometry test_geometry(int width, int height) {
  LabelGeometry geometry;
  geometry.camera.fx = 572.4;
  geometry.camera.fy = 573.6;
  geometry.camera.cx = 0.5 * width + 3.25;
  geometry.camera.cy = 0.5 * height - 1.5;
  Pose a, b;
  a.R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  a.t_mm = {-40.5, 12.25, 900.0};
  b.R = Eigen::AngleAxisd(-2.1, Eigen::Vector3d(-1, 0.5, 0.2).normalized()).toRotationMatrix();
  b.t_mm = {60.0, -30.0, 1100.0};
  geometry.cam_from_obj = {a, b};
  return geometry;
}

/// `labels` as a version-3 or -4 file stores them: depth 0 outside `region`.
LabelImage with_depth_region(LabelImage labels, const std::vector<uint8_t>& region) {
  for (size_t i = 0; i < region.size(); ++i) {
    if (!region[i]) labels.depth_mm[i] = 0.0f;
  }
  return labels;
}

TEST(LabelFilePredicted, RoundTripIsBitExactWithAnyGeometry) {
  const fs::path dir = test::fresh_temp_dir();
  for (const auto& [w, h] :
       {std::pair{64, 48}, std::pair{1, 1}, std::pair{3, 7}, std::pair{641, 17}}) {
    const LabelImage labels = consistent_labels(w, h, 41);
    const std::vector<uint8_t> region = test_depth_region(labels);
    for (const LabelCompression compression : {LabelCompression::kFast, LabelCompression::kSmall}) {
      write_label_exr(dir / "l.exr", labels, {}, LabelFormat::kPredicted, compression, region,
                      test_geometry(w, h));
      EXPECT_EQ(label_file_format(dir / "l.exr"), LabelFormat::kPredicted);
      expect_equal_labels(read_label_exr(dir / "l.exr", w, h, kTestAnchors),
                          with_depth_region(labels, region));
    }
  }
}

/// A rough tilted plane of instance 1 (a scanned mesh's relief of +-2 mm) as the label pass sees
/// it through test_geometry's camera: the depth of each pixel's ray (float) and the object
/// coordinates of the hit, computed in float from the double hit point (so a few ulps from what
/// the stored depth predicts), and noisy from one pixel to the next, as on the LM-O models.
LabelImage rough_plane_labels(int width, int height, const LabelGeometry& geometry) {
  LabelImage labels;
  labels.resize(width, height);
  const Pose& pose = geometry.cam_from_obj[0];
  const Eigen::Vector3d normal = pose.R.col(2);  // the plane z_obj = 0
  std::mt19937 random(44);
  std::uniform_real_distribution<double> relief(-2.0, 2.0);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const size_t i = static_cast<size_t>(v) * width + u;
      const Eigen::Vector3d ray = geometry.camera.ray_direction_z1(u, v);
      const double z = normal.dot(pose.t_mm) / normal.dot(ray) + relief(random);
      const Eigen::Vector3f obj = (pose.R.transpose() * (ray * z - pose.t_mm)).cast<float>();
      labels.instance[i] = 1;
      labels.region[i] = 1;
      labels.depth_mm[i] = static_cast<float>(z);
      labels.obj_x[i] = obj.x();
      labels.obj_y[i] = obj.y();
      labels.obj_z[i] = obj.z();
    }
  }
  return labels;
}

TEST(LabelFilePredicted, ObjectCoordinatesCostFewBitsWhereTheyFollowDepthAndPose) {
  const fs::path dir = test::fresh_temp_dir();
  const int w = 160, h = 120;
  const LabelGeometry geometry = test_geometry(w, h);
  const LabelImage labels = rough_plane_labels(w, h, geometry);
  const std::vector<uint8_t> region(labels.pixel_count(), 1);
  write_label_exr(dir / "v3.exr", labels, {}, LabelFormat::kCompactSilhouetteDepth,
                  LabelCompression::kFast, region);
  write_label_exr(dir / "v4.exr", labels, {}, LabelFormat::kPredicted, LabelCompression::kFast,
                  region, geometry);
  const auto v3 = fs::file_size(dir / "v3.exr"), v4 = fs::file_size(dir / "v4.exr");
  EXPECT_LT(v4, v3 * 6 / 10) << "version 3 " << v3 << " bytes, version 4 " << v4;
  const LabelImage read = read_label_exr(dir / "v4.exr");
  for (const auto& [a, b] :
       {std::pair{&read.obj_x, &labels.obj_x}, std::pair{&read.obj_y, &labels.obj_y},
        std::pair{&read.obj_z, &labels.obj_z}, std::pair{&read.depth_mm, &labels.depth_mm}}) {
    EXPECT_TRUE(bitwise_equal(*a, *b));
  }
  // The prediction is the documented formula: pixel (u, v) at depth z through the camera, in
  // the object frame.
  const std::array<float, 3> p = predict_object_coordinates(
      17, 5, labels.depth_mm[5 * w + 17], geometry.camera, geometry.cam_from_obj[0]);
  const Eigen::Vector3d expected = geometry.cam_from_obj[0].inverse().apply(
      geometry.camera.back_project(17, 5, labels.depth_mm[5 * w + 17]));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(p[k], expected[k], 1e-4) << k;
}

TEST(LabelFilePredicted, HeaderCarriesTheCameraAndEveryPose) {
  const fs::path file = test::fresh_temp_dir() / "000000.exr";
  const LabelImage labels = consistent_labels(32, 24, 42);
  LabelGeometry geometry = test_geometry(32, 24);
  // 11 poses: "rdpnPose.10" sorts before "rdpnPose.2", and every one is written.
  while (geometry.cam_from_obj.size() < 11)
    geometry.cam_from_obj.push_back(geometry.cam_from_obj[0]);
  write_label_exr(file, labels, {}, LabelFormat::kPredicted, LabelCompression::kFast,
                  test_depth_region(labels), geometry);
  const ExrHeader header = parse_exr_header(read_file(file));
  EXPECT_EQ(header.attribute_types.at("rdpnCameraK"), "m33d");
  EXPECT_EQ(header.attribute_types.at("rdpnLabelVersion"), "int");
  for (int i = 1; i <= 11; ++i) {
    EXPECT_EQ(header.attribute_types.at("rdpnPose." + std::to_string(i)), "m44d") << i;
  }
  EXPECT_EQ(
      header.attribute_types.count("rdpnPose.0") + header.attribute_types.count("rdpnPose.12"), 0u);
#ifdef RDPN_TEST_HAVE_IMF
  Imf::InputFile in(file.c_str());
  const auto& K = in.header().typedAttribute<Imf::M33dAttribute>("rdpnCameraK").value();
  EXPECT_EQ(K[0][0], geometry.camera.fx);
  EXPECT_EQ(K[0][2], geometry.camera.cx);
  EXPECT_EQ(K[1][1], geometry.camera.fy);
  EXPECT_EQ(K[1][2], geometry.camera.cy);
  EXPECT_EQ(K[2][2], 1.0);
  const auto& M = in.header().typedAttribute<Imf::M44dAttribute>("rdpnPose.2").value();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) EXPECT_EQ(M[r][c], geometry.cam_from_obj[1].R(r, c));
    EXPECT_EQ(M[r][3], geometry.cam_from_obj[1].t_mm[r]);
  }
  EXPECT_EQ(M[3][3], 1.0);
#endif
}

/// `file` with the header bytes `from` replaced by `to` (the same length).
void replace_in_file(const fs::path& file, const std::string& from, const std::string& to) {
  std::string bytes = read_file(file);
  const size_t at = bytes.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  bytes.replace(at, from.size(), to);
  test::write_text(file, bytes);
}

TEST(LabelFilePredicted, MissingPoseOrCameraIsAnErrorNamingTheAttribute) {
  const fs::path dir = test::fresh_temp_dir();
  const LabelImage labels = consistent_labels(16, 12, 43);
  const std::vector<uint8_t> region = test_depth_region(labels);
  size_t first_of_two = 0;
  while (labels.instance[first_of_two] != 2) ++first_of_two;
  const fs::path pose = dir / "pose.exr", camera = dir / "camera.exr";
  for (const fs::path& file : {pose, camera}) {
    write_label_exr(file, labels, {}, LabelFormat::kPredicted, LabelCompression::kFast, region,
                    test_geometry(16, 12));
  }
  replace_in_file(pose, std::string("rdpnPose.2") + '\0', std::string("rdpnPose.7") + '\0');
  EXPECT_EQ(test::error_of([&] { read_label_exr(pose); }),
            pose.string() + ": rdpnPose.2: expected an m44d attribute (the pose of instance 2, " +
                "shown at pixel (" + std::to_string(first_of_two % 16) + ", " +
                std::to_string(first_of_two / 16) + ")), found none");
  replace_in_file(camera, std::string("rdpnCameraK") + '\0', std::string("rdpnCameraQ") + '\0');
  EXPECT_EQ(
      test::error_of([&] { read_label_exr(camera); }),
      camera.string() +
          ": rdpnCameraK: expected an m33d attribute (version 4's camera matrix), found none");
  // The writer needs a pose for every instance it stores.
  LabelGeometry one_pose = test_geometry(16, 12);
  one_pose.cam_from_obj.resize(1);
  const fs::path other = dir / "one_pose.exr";
  EXPECT_THROW(write_label_exr(other, labels, {}, LabelFormat::kPredicted, LabelCompression::kFast,
                               region, one_pose),
               InternalError);
  EXPECT_FALSE(fs::exists(other));
}

TEST(LabelFileCompact, MissingCodedChannelIsAnError) {
  const fs::path file = test::fresh_temp_dir() / "missing.exr";
  write_label_exr(file, consistent_labels(16, 12, 26), {}, LabelFormat::kCompact);
  std::string bytes = read_file(file);
  const size_t at = bytes.find(std::string("obj.Y.dlo") + '\0');
  ASSERT_NE(at, std::string::npos);
  bytes[at + 4] = 'W';
  test::write_text(file, bytes);
  EXPECT_EQ(test::error_of([&] { read_label_exr(file); }),
            file.string() + ": channel \"obj.Y.dlo\": expected a HALF channel, found missing");
}

TEST(LabelFileCompact, IsSmallerThanPlainOnSmoothMaps) {
  // A plane's depth everywhere and smooth object coordinates on a disc: what rendered frames hold.
  const int w = 320, h = 240;
  LabelImage labels;
  labels.resize(w, h);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      labels.depth_mm[i] = 900.0f / (1.0f + 0.0011f * v + 0.0002f * u);
      if ((u - 160) * (u - 160) + (v - 120) * (v - 120) > 80 * 80) continue;
      labels.instance[i] = 1;
      labels.obj_x[i] = 0.37f * static_cast<float>(u - 160) + 0.01f * static_cast<float>(v);
      labels.obj_y[i] = 0.41f * static_cast<float>(v - 120);
      labels.obj_z[i] = 50.0f - 0.002f * static_cast<float>((u - 160) * (u - 160));
      const AnchorSet& set = test_anchors(1);
      const Eigen::Vector3f obj(labels.obj_x[i], labels.obj_y[i], labels.obj_z[i]);
      const int nearest = set.nearest(obj);
      labels.region[i] = static_cast<uint32_t>(nearest) + 1;
      const Eigen::Vector3f residual = obj - set[nearest];
      labels.res_x[i] = residual.x();
      labels.res_y[i] = residual.y();
      labels.res_z[i] = residual.z();
    }
  }
  const fs::path dir = test::fresh_temp_dir();
  write_label_exr(dir / "plain.exr", labels, {}, LabelFormat::kPlain);
  write_label_exr(dir / "compact.exr", labels, {}, LabelFormat::kCompact);
  const auto plain = fs::file_size(dir / "plain.exr"), compact = fs::file_size(dir / "compact.exr");
  EXPECT_LT(compact * 3, plain) << compact << " against " << plain << " bytes";
  expect_equal_labels(read_label_exr(dir / "compact.exr", kTestAnchors), labels);
  // The LZ encoder: the same maps, fewer bytes.
  write_label_exr(dir / "small.exr", labels, {}, LabelFormat::kCompact, LabelCompression::kSmall);
  EXPECT_LT(fs::file_size(dir / "small.exr"), compact);
  expect_equal_labels(read_label_exr(dir / "small.exr", kTestAnchors), labels);
}

#ifdef RDPN_TEST_HAVE_IMF
TEST(LabelFileCompact, PlainImfInputFileDecodesWithTheDocumentedRunningSum) {
  const fs::path file = test::fresh_temp_dir() / "000002.exr";
  const int w = 40, h = 30;
  const LabelImage labels = consistent_labels(w, h, 27);
  write_label_exr(file, labels, {}, LabelFormat::kCompact);
  Imf::InputFile in(file.c_str());
  std::vector<uint16_t> hi(labels.pixel_count()), lo(labels.pixel_count());
  Imf::FrameBuffer buffer;
  buffer.insert("depth.dhi", Imf::Slice(Imf::HALF, reinterpret_cast<char*>(hi.data()), 2, 2 * w));
  buffer.insert("depth.dlo", Imf::Slice(Imf::HALF, reinterpret_cast<char*>(lo.data()), 2, 2 * w));
  in.setFrameBuffer(buffer);
  in.readPixels(0, h - 1);
  std::vector<float> depth(labels.pixel_count());
  for (int v = 0; v < h; ++v) {
    uint32_t bits = 0;
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      bits += (static_cast<uint32_t>(hi[i]) << 16) | lo[i];
      std::memcpy(&depth[i], &bits, 4);
    }
  }
  EXPECT_TRUE(bitwise_equal(depth, labels.depth_mm));
}
#endif

}  // namespace
}  // namespace rdpn
