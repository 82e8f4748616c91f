#include "render/image_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <string>

#include "render/atomic_file.h"
#include "render/error.h"
#include "tests/render/error_of.h"
#include "tests/render/test_paths.h"

namespace rdpn {
namespace {
namespace fs = std::filesystem;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

void write_bytes(const fs::path& file, const std::string& bytes) {
  std::ofstream out(file, std::ios::binary);
  out << bytes;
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
  write_bytes(dir / "garbage.png", "not a png at all");
  message = test::error_of([&] { read_image(dir / "garbage.png"); });
  EXPECT_TRUE(contains(message, (dir / "garbage.png").string())) << message;
  EXPECT_TRUE(contains(message, "decode")) << message;
  write_bytes(dir / "empty.png", "");
  EXPECT_THROW(read_image(dir / "empty.png"), Error);
}

TEST(ImageIoErrors, UnwritableFolderLeavesNothing) {
  const fs::path dir = test::fresh_temp_dir();
  write_bytes(dir / "regular_file", "not a folder");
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

}  // namespace
}  // namespace rdpn
