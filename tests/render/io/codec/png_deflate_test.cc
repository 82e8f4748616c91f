#include "render/io/codec/png_deflate.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <vector>

namespace rdpn {
namespace {

cv::Mat decoded(const std::string& png) {
  const std::vector<uchar> bytes(png.begin(), png.end());
  return cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
}

PngPixels layout_of(const cv::Mat& image) {
  return image.type() == CV_8UC3    ? PngPixels::kBgr8
         : image.type() == CV_16UC1 ? PngPixels::kGrey16
                                    : PngPixels::kGrey8;
}

// Random pixels (incompressible), smooth ones and a constant image, of every layout and odd
// sizes, decoded by OpenCV's libpng: the same pixels, channel order and bit depth.
TEST(PngDeflate, OpenCvDecodesThePixelsOfEveryLayout) {
  cv::RNG random(7);
  for (const int type : {CV_8UC1, CV_8UC3, CV_16UC1}) {
    for (const cv::Size size : {cv::Size(1, 1), cv::Size(3, 7), cv::Size(641, 17)}) {
      cv::Mat noise(size, type), smooth(size, type), flat(size, type, cv::Scalar::all(200));
      random.fill(noise, cv::RNG::UNIFORM, 0, type == CV_16UC1 ? 65536 : 256);
      for (int v = 0; v < size.height; ++v) {
        for (int u = 0; u < size.width; ++u) {
          if (type == CV_16UC1) smooth.at<uint16_t>(v, u) = static_cast<uint16_t>(6000 + 3 * u + v);
          if (type == CV_8UC1) smooth.at<uint8_t>(v, u) = static_cast<uint8_t>(u + 2 * v);
          if (type == CV_8UC3) smooth.at<cv::Vec3b>(v, u) = cv::Vec3b(u % 256, v % 256, 9);
        }
      }
      for (const cv::Mat* image : {&noise, &smooth, &flat}) {
        const cv::Mat back = decoded(encode_png_deflate(image->data, image->cols, image->rows,
                                                        image->step[0], layout_of(*image)));
        ASSERT_EQ(back.type(), type) << size;
        EXPECT_EQ(cv::norm(back, *image, cv::NORM_INF), 0.0) << type << " " << size;
      }
    }
  }
}

TEST(PngDeflate, RowsOfAViewAreReadThroughItsStride) {
  cv::Mat whole(20, 30, CV_8UC3);
  cv::RNG(8).fill(whole, cv::RNG::UNIFORM, 0, 256);
  const cv::Mat view = whole(cv::Rect(3, 4, 11, 9));
  ASSERT_FALSE(view.isContinuous());
  const cv::Mat back =
      decoded(encode_png_deflate(view.data, view.cols, view.rows, view.step[0], PngPixels::kBgr8));
  EXPECT_EQ(cv::norm(back, view, cv::NORM_INF), 0.0);
}

TEST(PngDeflate, SmoothImagesAreSmallAndBytesAreAFunctionOfThePixels) {
  cv::Mat depth(480, 640, CV_16UC1);
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u)
      depth.at<uint16_t>(v, u) = static_cast<uint16_t>(7000 + u + v);
  }
  const std::string a = encode_png_deflate(depth.data, 640, 480, depth.step[0], PngPixels::kGrey16);
  const std::string b =
      encode_png_deflate(depth.clone().data, 640, 480, depth.step[0], PngPixels::kGrey16);
  EXPECT_EQ(a, b);
  EXPECT_LT(a.size(), depth.total() * 2 / 20) << "a plane's depth PNG should compress 20x";
}

}  // namespace
}  // namespace rdpn
