#include "render/io/image_io.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "render/io/codec/png_gray.h"
#include "render/util/atomic_file.h"
#include "render/util/error.h"
#include "tests/render/error_of.h"
#include "tests/render/test_paths.h"

namespace rdpn {
namespace {
namespace fs = std::filesystem;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(ImageIoDepth, QuantisationRoundsHalfAwayFromZero) {
  // Exact binary values, so the halves are exact: value = depth_mm / 0.25.
  const std::vector<float> depth = {0.0f, 0.125f,    0.12f,     0.375f,   1.0f,
                                    2.5f, 100.0625f, 16383.75f, 16383.8f, 0.0f};
  const cv::Mat png = depth_to_png16(depth, 5, 2, 0.25, "test depth");
  ASSERT_EQ(png.type(), CV_16UC1);
  ASSERT_EQ(png.cols, 5);
  ASSERT_EQ(png.rows, 2);
  const std::vector<uint16_t> expected = {0, 1, 0, 2, 4, 10, 400, 65535, 65535, 0};
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(png.at<uint16_t>(i / 5, i % 5), expected[i]) << "depth " << depth[i];
  }
}

TEST(ImageIoDepth, BopDefaultScaleSteps) {
  const std::vector<float> depth = {1234.56f, 1234.54f, 0.04f, 6553.5f};
  const cv::Mat png = depth_to_png16(depth, 4, 1, 0.1, "test depth");
  EXPECT_EQ(png.at<uint16_t>(0, 0), 12346);
  EXPECT_EQ(png.at<uint16_t>(0, 1), 12345);
  EXPECT_EQ(png.at<uint16_t>(0, 2), 0);
  EXPECT_EQ(png.at<uint16_t>(0, 3), 65535);
}

TEST(ImageIoDepth, OutOfRangeDepthNamesWhereAndPixel) {
  const std::string message = test::error_of([] {
    depth_to_png16({0.0f, 6553.6f}, 2, 1, 0.1, "scene 3, im 7 depth");
  });
  EXPECT_TRUE(contains(message, "scene 3, im 7 depth")) << message;
  EXPECT_TRUE(contains(message, "pixel (1, 0)")) << message;
  EXPECT_THROW(depth_to_png16({-1.0f}, 1, 1, 0.1, "w"), Error);
  EXPECT_THROW(depth_to_png16({std::numeric_limits<float>::quiet_NaN()}, 1, 1, 0.1, "w"), Error);
  EXPECT_THROW(depth_to_png16({std::numeric_limits<float>::infinity()}, 1, 1, 0.1, "w"), Error);
  EXPECT_THROW(depth_to_png16({1.0f}, 1, 1, 0.0, "w"), Error);
  EXPECT_THROW(depth_to_png16({1.0f, 2.0f}, 1, 1, 0.1, "w"), InternalError);
}

TEST(ImageIoDepth, PngRoundTrip) {
  const fs::path file = test::fresh_temp_dir() / "000003.png";
  const int width = 64, height = 48;
  std::vector<float> depth(width * height);
  for (int i = 0; i < width * height; ++i) depth[i] = i % 7 == 0 ? 0.0f : 500.0f + 0.37f * i;
  const cv::Mat png = depth_to_png16(depth, width, height, 0.1, file.string());
  write_image(file, png);
  EXPECT_FALSE(fs::exists(temporary_path_for(file)));
  const cv::Mat back = read_image(file);
  ASSERT_EQ(back.type(), CV_16UC1);
  EXPECT_EQ(cv::countNonZero(back != png), 0);
  const std::vector<float> mm = read_depth_mm(file, 0.1, width, height);
  ASSERT_EQ(mm.size(), depth.size());
  for (int i = 0; i < width * height; ++i) {
    const uint16_t value = png.at<uint16_t>(i / width, i % width);
    EXPECT_EQ(mm[i], static_cast<float>(value * 0.1)) << i;
    EXPECT_LE(std::abs(mm[i] - depth[i]), 0.05f + 1e-3f) << i;  // half a quantisation step
  }
}

TEST(ImageIoDepth, ReadDepthRejectsWrongTypeAndSize) {
  const fs::path dir = test::fresh_temp_dir();
  write_image(dir / "mask.png", cv::Mat(4, 6, CV_8UC1, cv::Scalar(255)));
  std::string message = test::error_of([&] { read_depth_mm(dir / "mask.png", 0.1, 6, 4); });
  EXPECT_TRUE(contains(message, (dir / "mask.png").string())) << message;
  EXPECT_TRUE(contains(message, "expected a single-channel uint16 depth image")) << message;
  write_image(dir / "depth.png", cv::Mat(4, 6, CV_16UC1, cv::Scalar(1000)));
  message = test::error_of([&] { read_depth_mm(dir / "depth.png", 0.1, 640, 480); });
  EXPECT_EQ(message, (dir / "depth.png").string() + ": size: expected 640 x 480, found 6 x 4");
  write_image(dir / "rgb16.png", cv::Mat(4, 6, CV_16UC3, cv::Scalar(1, 2, 3)));
  EXPECT_THROW(read_depth_mm(dir / "rgb16.png", 0.1, 6, 4), Error);
}

TEST(ImageIoFiles, MaskAndColourRoundTrip) {
  const fs::path dir = test::fresh_temp_dir();
  cv::Mat mask(30, 40, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(5, 6, 10, 12)).setTo(255);
  write_image(dir / "000000_000001.png", mask);
  const cv::Mat mask_back = read_image(dir / "000000_000001.png");
  ASSERT_EQ(mask_back.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(mask_back != mask), 0);

  cv::Mat rgb(30, 40, CV_8UC3);
  cv::randu(rgb, 0, 256);
  write_image(dir / "000000.png", rgb);
  const cv::Mat rgb_back = read_image(dir / "000000.png");
  ASSERT_EQ(rgb_back.type(), CV_8UC3);
  EXPECT_EQ(cv::norm(rgb_back, rgb, cv::NORM_INF), 0.0);

  write_image(dir / "000000.jpg", rgb);
  const cv::Mat jpg_back = read_image(dir / "000000.jpg");
  EXPECT_EQ(jpg_back.type(), CV_8UC3);
  EXPECT_EQ(jpg_back.size(), rgb.size());
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 3)
      << "no temporary files left";
}

TEST(ImageIoFiles, IdenticalImagesGiveIdenticalBytes) {
  const fs::path dir = test::fresh_temp_dir();
  cv::Mat depth(48, 64, CV_16UC1);
  cv::randu(depth, 0, 65535);
  write_image(dir / "a.png", depth);
  write_image(dir / "b.png", depth.clone());
  EXPECT_EQ(read_file(dir / "a.png"), read_file(dir / "b.png"));
}

TEST(ImageIoFiles, MaskWithABoxHintGivesTheSameBytes) {
  const fs::path dir = test::fresh_temp_dir();
  // A disc and a ring cut by the box's edges, and an empty mask; boxes tight, loose, touching
  // the image's edges, larger than the image and empty (for the empty mask).
  cv::Mat mask(48, 64, CV_8UC1, cv::Scalar(0));
  cv::circle(mask, {20, 30}, 9, cv::Scalar(255), cv::FILLED);
  cv::circle(mask, {40, 20}, 12, cv::Scalar(255), 2);
  const cv::Rect tight = cv::boundingRect(mask);
  for (const cv::Rect& box :
       {tight, cv::Rect(tight.x - 3, tight.y - 1, tight.width + 5, tight.height + 2),
        cv::Rect(0, 0, 64, 48), cv::Rect(-10, -10, 100, 100),
        cv::Rect(tight.x, 0, tight.width, 48)}) {
    write_image(dir / "plain.png", mask);
    write_mask_png(dir / "hinted.png", mask, box);
    EXPECT_EQ(read_file(dir / "hinted.png"), read_file(dir / "plain.png")) << box;
    EXPECT_EQ(cv::countNonZero(read_image(dir / "hinted.png") != mask), 0) << box;
  }
  const cv::Mat empty(48, 64, CV_8UC1, cv::Scalar(0));
  write_image(dir / "plain.png", empty);
  for (const cv::Rect& box : {cv::Rect(), cv::Rect(3, 4, 5, 6)}) {
    write_mask_png(dir / "hinted.png", empty, box);
    EXPECT_EQ(read_file(dir / "hinted.png"), read_file(dir / "plain.png")) << box;
  }
  // Images that are not masks go to write_image as they are.
  cv::Mat noise(48, 64, CV_8UC1);
  cv::randu(noise, 0, 256);
  write_image(dir / "plain.png", noise);
  write_mask_png(dir / "hinted.png", noise, cv::Rect(0, 0, 64, 48));
  EXPECT_EQ(read_file(dir / "hinted.png"), read_file(dir / "plain.png"));
}

TEST(ImageIoErrors, ReadMissingOrUndecodable) {
  const fs::path dir = test::fresh_temp_dir();
  std::string message = test::error_of([&] { read_image(dir / "absent.png"); });
  EXPECT_TRUE(contains(message, (dir / "absent.png").string())) << message;
  EXPECT_TRUE(contains(message, "no such file")) << message;
  test::write_text(dir / "garbage.png", "not a png at all");
  message = test::error_of([&] { read_image(dir / "garbage.png"); });
  EXPECT_TRUE(contains(message, (dir / "garbage.png").string())) << message;
  EXPECT_TRUE(contains(message, "decode")) << message;
  test::write_text(dir / "empty.png", "");
  EXPECT_THROW(read_image(dir / "empty.png"), Error);
  // A PNG's first bytes with "DICM" at byte 128: OpenCV would hand it to GDCM, which aborts on
  // such files (fuzz_png; corpus png/gdcm_dicm_abort_crash.png); it is an error naming the file.
  std::string dicom = "\x89PNG\r\n\x1a\n" + std::string(120, '\0') + "DICM" + std::string(16, '\0');
  test::write_text(dir / "dicom.png", dicom);
  message = test::error_of([&] { read_image(dir / "dicom.png"); });
  EXPECT_TRUE(contains(message, (dir / "dicom.png").string())) << message;
  EXPECT_TRUE(contains(message, "DICOM")) << message;
}

TEST(ImageIoErrors, UnwritableFolderLeavesNothing) {
  const fs::path dir = test::fresh_temp_dir();
  test::write_text(dir / "regular_file", "not a folder");
  const fs::path file = dir / "regular_file" / "000000.png";
  const std::string message =
      test::error_of([&] { write_image(file, cv::Mat(4, 4, CV_16UC1, cv::Scalar(7))); });
  EXPECT_TRUE(contains(message, file.string())) << message;
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(temporary_path_for(file)));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(ImageIoErrors, UnsupportedImagesAndFormats) {
  const fs::path dir = test::fresh_temp_dir();
  std::string message =
      test::error_of([&] { write_image(dir / "x.unknownext", cv::Mat(4, 4, CV_8UC1)); });
  EXPECT_TRUE(contains(message, (dir / "x.unknownext").string())) << message;
  message = test::error_of([&] { write_image(dir / "d.jpg", cv::Mat(4, 4, CV_16UC1)); });
  EXPECT_TRUE(contains(message, "8-bit")) << message;
  EXPECT_THROW(write_image(dir / "f.png", cv::Mat(4, 4, CV_32FC1)), Error);
  EXPECT_THROW(write_image(dir / "e.png", cv::Mat()), Error);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 0);
}

// --- grayscale PNG decoder (png_gray.h), against OpenCV ------------------------------------------

/// A PNG file of a CV_8UC1 or CV_16UC1 image written here, not by libpng: row v filtered with
/// filters[v % filters.size()] (0 None .. 4 Paeth), the zlib stream (level `level`) split into
/// IDAT chunks of `idat_size` bytes, a tEXt chunk before and after them.
std::string png_with_filters(const cv::Mat& image, const std::vector<int>& filters, int level,
                             size_t idat_size) {
  const int bpp = image.depth() == CV_8U ? 1 : 2;
  const size_t n = static_cast<size_t>(image.cols) * bpp;
  std::vector<uint8_t> raw, prior(n, 0), line(n);
  for (int v = 0; v < image.rows; ++v) {
    for (int u = 0; u < image.cols; ++u) {
      const int value = bpp == 1 ? image.at<uint8_t>(v, u) : image.at<uint16_t>(v, u);
      if (bpp == 1) line[u] = static_cast<uint8_t>(value);
      if (bpp == 2) line[2 * u] = static_cast<uint8_t>(value >> 8);
      if (bpp == 2) line[2 * u + 1] = static_cast<uint8_t>(value & 255);
    }
    const int type = filters[static_cast<size_t>(v) % filters.size()];
    raw.push_back(static_cast<uint8_t>(type));
    for (size_t i = 0; i < n; ++i) {
      const int a = i >= static_cast<size_t>(bpp) ? line[i - bpp] : 0, b = prior[i];
      const int c = i >= static_cast<size_t>(bpp) ? prior[i - bpp] : 0;
      int predictor = 0;
      if (type == 1) predictor = a;
      if (type == 2) predictor = b;
      if (type == 3) predictor = (a + b) / 2;
      if (type == 4) {
        const int pa = std::abs(b - c), pb = std::abs(a - c), pc = std::abs(a + b - 2 * c);
        predictor = (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
      }
      raw.push_back(static_cast<uint8_t>(line[i] - predictor));
    }
    prior = line;
  }
  uLongf zlib_size = compressBound(raw.size());
  std::vector<uint8_t> zlib(zlib_size);
  EXPECT_EQ(compress2(zlib.data(), &zlib_size, raw.data(), raw.size(), level), Z_OK);
  zlib.resize(zlib_size);

  std::string file("\x89PNG\r\n\x1a\n", 8);
  auto be32 = [](std::string& out, uint32_t x) {
    for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<char>(x >> shift));
  };
  auto chunk = [&](const char* type, const std::string& data) {
    be32(file, static_cast<uint32_t>(data.size()));
    const std::string body = type + data;
    file += body;
    be32(file, static_cast<uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(body.data()),
                                           static_cast<uInt>(body.size()))));
  };
  std::string header;
  be32(header, static_cast<uint32_t>(image.cols));
  be32(header, static_cast<uint32_t>(image.rows));
  header += std::string{static_cast<char>(8 * bpp), 0, 0, 0, 0};
  chunk("IHDR", header);
  chunk("tEXt", std::string("Comment\0before", 14));
  for (size_t at = 0; at < zlib.size(); at += idat_size) {
    const size_t size = std::min(idat_size, zlib.size() - at);
    chunk("IDAT", std::string(reinterpret_cast<const char*>(zlib.data()) + at, size));
  }
  chunk("tEXt", std::string("Comment\0after", 13));
  chunk("IEND", "");
  return file;
}

/// A test image: random samples, or a smooth ramp with random noise (so filters predict well).
cv::Mat test_image(int rows, int cols, int type, bool smooth, int seed) {
  cv::Mat image(rows, cols, type);
  cv::RNG rng(static_cast<uint64_t>(seed));
  const int top = type == CV_8UC1 ? 255 : 65535;
  for (int v = 0; v < rows; ++v) {
    for (int u = 0; u < cols; ++u) {
      const int value = smooth ? std::min(top, (v * 37 + u * 11) % (top + 1) + rng.uniform(0, 3))
                               : rng.uniform(0, top + 1);
      if (type == CV_8UC1) image.at<uint8_t>(v, u) = static_cast<uint8_t>(value);
      if (type == CV_16UC1) image.at<uint16_t>(v, u) = static_cast<uint16_t>(value);
    }
  }
  return image;
}

/// Decodes `bytes` with png_gray.h (expected to take it) and with OpenCV: same type and pixels,
/// and read_image of them as a file gives the same.
void expect_decodes_like_opencv(const std::string& bytes, const std::string& what) {
  SCOPED_TRACE(what);
  const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
  const cv::Mat expected = cv::imdecode(buffer, cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(expected.empty());
  GrayPng png;
  std::string problem;
  ASSERT_TRUE(
      decode_gray_png(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), png, &problem))
      << problem;
  ASSERT_EQ(png.width, expected.cols);
  ASSERT_EQ(png.height, expected.rows);
  ASSERT_EQ(png.bit_depth, expected.depth() == CV_8U ? 8 : 16);
  int differing = 0;
  for (int v = 0; v < expected.rows; ++v) {
    for (int u = 0; u < expected.cols; ++u) {
      const int value =
          expected.depth() == CV_8U ? expected.at<uint8_t>(v, u) : expected.at<uint16_t>(v, u);
      differing += png.sample(v, u) != value;
    }
  }
  EXPECT_EQ(differing, 0);
  const cv::Mat read = decode_image("test.png", bytes);
  ASSERT_EQ(read.type(), expected.type());
  EXPECT_EQ(cv::norm(read, expected, cv::NORM_INF), 0.0);
}

const std::vector<cv::Size> kOddSizes = {{1, 1}, {3, 5}, {17, 9}, {64, 48}, {641, 3}, {2, 130}};

TEST(GrayPng, EveryFilterTypeOwnEncoder) {
  const std::vector<std::vector<int>> filter_sets = {{0}, {1}, {2}, {3}, {4}, {4, 3, 2, 1, 0}};
  int seed = 0;
  for (int type : {CV_8UC1, CV_16UC1}) {
    for (const cv::Size& size : kOddSizes) {
      for (bool smooth : {false, true}) {
        const cv::Mat image = test_image(size.height, size.width, type, smooth, ++seed);
        for (const std::vector<int>& filters : filter_sets) {
          for (size_t idat : {size_t{7}, size_t{1} << 20}) {
            expect_decodes_like_opencv(
                png_with_filters(image, filters, smooth ? 9 : 1, idat),
                std::to_string(size.width) + " x " + std::to_string(size.height) + ", type " +
                    std::to_string(type) + ", filter " + std::to_string(filters.front()) +
                    (filters.size() > 1 ? " mixed" : "") + ", IDAT " + std::to_string(idat));
          }
        }
      }
    }
  }
}

TEST(GrayPng, OpenCvWrittenAllLevelsAndStrategies) {
  int seed = 100;
  for (int type : {CV_8UC1, CV_16UC1}) {
    for (const cv::Size& size : kOddSizes) {
      ++seed;
      const cv::Mat image = test_image(size.height, size.width, type, (seed & 1) != 0, seed);
      for (int strategy : {cv::IMWRITE_PNG_STRATEGY_DEFAULT, cv::IMWRITE_PNG_STRATEGY_FILTERED,
                           cv::IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY, cv::IMWRITE_PNG_STRATEGY_RLE,
                           cv::IMWRITE_PNG_STRATEGY_FIXED}) {
        for (int level : {0, 1, 3, 6, 9}) {
          std::vector<uchar> bytes;
          ASSERT_TRUE(cv::imencode(
              ".png", image, bytes,
              {cv::IMWRITE_PNG_COMPRESSION, level, cv::IMWRITE_PNG_STRATEGY, strategy}));
          expect_decodes_like_opencv(
              std::string(bytes.begin(), bytes.end()),
              "OpenCV level " + std::to_string(level) + " strategy " + std::to_string(strategy) +
                  ", " + std::to_string(size.width) + " x " + std::to_string(size.height));
        }
      }
    }
  }
}

TEST(GrayPng, ProjectWrittenMasksAndDepth) {
  const fs::path dir = test::fresh_temp_dir();
  cv::Mat mask(30, 41, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(5, 6, 10, 12)).setTo(255);
  write_image(dir / "mask.png", mask);  // the run-length encoder of write_image
  expect_decodes_like_opencv(read_file(dir / "mask.png"), "mask");
  write_image(dir / "depth.png", test_image(47, 63, CV_16UC1, true, 7));
  expect_decodes_like_opencv(read_file(dir / "depth.png"), "depth");
}

TEST(GrayPng, OtherPngsGoToOpenCv) {
  const fs::path dir = test::fresh_temp_dir();
  std::vector<std::pair<std::string, cv::Mat>> others = {
      {"rgb.png", test_image(9, 7, CV_8UC1, false, 1)},
      {"bilevel.png", cv::Mat(9, 7, CV_8UC1, cv::Scalar(255))}};
  cv::cvtColor(others[0].second, others[0].second, cv::COLOR_GRAY2BGR);
  for (const auto& [name, image] : others) {
    std::vector<uchar> bytes;
    const std::vector<int> params =
        name == "bilevel.png" ? std::vector<int>{cv::IMWRITE_PNG_BILEVEL, 1} : std::vector<int>{};
    ASSERT_TRUE(cv::imencode(".png", image, bytes, params));
    GrayPng png;
    EXPECT_FALSE(decode_gray_png(bytes.data(), bytes.size(), png)) << name;
    const cv::Mat read = decode_image(name, std::string(bytes.begin(), bytes.end()));
    const cv::Mat expected = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(read.type(), expected.type()) << name;
    EXPECT_EQ(cv::norm(read, expected, cv::NORM_INF), 0.0) << name;
  }
}

/// The byte offset of the first chunk of `type` in a PNG file (its length field).
size_t chunk_offset(const std::string& file, const char* type) {
  const size_t at = file.find(type);
  EXPECT_NE(at, std::string::npos) << type;
  return at - 4;
}

TEST(GrayPng, CorruptFilesNameTheFileAndTheProblem) {
  const fs::path dir = test::fresh_temp_dir();
  const std::string good =
      png_with_filters(test_image(20, 30, CV_16UC1, true, 3), {4, 1}, 6, 1 << 20);
  std::string bad_crc = good;
  bad_crc[chunk_offset(good, "IDAT") + 10] ^= 0x40;
  std::string bad_filter = png_with_filters(test_image(20, 30, CV_8UC1, true, 3), {5}, 6, 1 << 20);
  std::string short_stream = good;  // the IDAT data cut short (CRC fixed): too few image bytes
  {
    const size_t at = chunk_offset(good, "IDAT");
    const uint32_t length =
        (static_cast<uint8_t>(good[at]) << 24) | (static_cast<uint8_t>(good[at + 1]) << 16) |
        (static_cast<uint8_t>(good[at + 2]) << 8) | static_cast<uint8_t>(good[at + 3]);
    const uint32_t kept = length / 2;
    std::string body = "IDAT" + good.substr(at + 8, kept);
    std::string chunk;
    for (int shift = 24; shift >= 0; shift -= 8) chunk.push_back(static_cast<char>(kept >> shift));
    chunk += body;
    const uint32_t crc = static_cast<uint32_t>(
        crc32(0, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size())));
    for (int shift = 24; shift >= 0; shift -= 8) chunk.push_back(static_cast<char>(crc >> shift));
    short_stream = good.substr(0, at) + chunk + good.substr(at + 12 + length);
  }
  const std::vector<std::pair<std::string, std::string>> cases = {
      {bad_crc, "CRC mismatch"},
      {bad_filter, "filter type 5"},
      {short_stream, "IDAT"},
      {good.substr(0, chunk_offset(good, "IDAT") + 40), "truncated"},
      {good.substr(0, good.size() - 6), "truncated"}};
  int index = 0;
  for (const auto& [bytes, problem_text] : cases) {
    SCOPED_TRACE(problem_text + " " + std::to_string(index));
    GrayPng png;
    std::string problem;
    EXPECT_FALSE(decode_gray_png(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), png,
                                 &problem));
    EXPECT_TRUE(contains(problem, problem_text)) << problem;
    const fs::path file = dir / ("corrupt" + std::to_string(index++) + ".png");
    test::write_text(file, bytes);
    const std::string message = test::error_of([&] { read_image(file); });
    EXPECT_TRUE(contains(message, file.string())) << message;
    EXPECT_TRUE(contains(message, problem_text)) << message;
  }
  // Every truncation of a good file is an error naming the file, never a wrong image.
  const fs::path file = dir / "cut.png";
  for (size_t size = 0; size + 1 < good.size(); size += 7) {
    test::write_text(file, good.substr(0, size));
    EXPECT_TRUE(contains(test::error_of([&] { read_image(file); }), file.string())) << size;
  }
}

}  // namespace
}  // namespace rdpn
