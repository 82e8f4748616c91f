// libFuzzer target: the image reader of depth, mask and colour files (read_image,
// render/io/image_io.h), whose grayscale PNGs go through the project's decoder
// (render/io/codec/png_gray.h) and everything else through OpenCV. Two contracts:
//   - read_image returns an image or throws rdpn::Error;
//   - decode_gray_png takes only files that OpenCV's imdecode(IMREAD_UNCHANGED) decodes to the
//     same samples (png_gray.h): when it accepts the bytes, both must give the same image.
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "render/io/codec/png_gray.h"
#include "render/io/image_io.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto file = rdpn::fuzz::write_input("image.png", data, size);
  rdpn::fuzz::expect_ok_or_error([&] { rdpn::read_image(file); });

  static rdpn::GrayPng png;
  if (!rdpn::decode_gray_png(data, size, png)) return 0;
  const cv::Mat reference = cv::imdecode(
      cv::Mat(1, static_cast<int>(size), CV_8U, const_cast<uint8_t*>(data)), cv::IMREAD_UNCHANGED);
  const int type = png.bit_depth == 8 ? CV_8UC1 : CV_16UC1;
  if (reference.empty() || reference.type() != type || reference.cols != png.width ||
      reference.rows != png.height) {
    __builtin_trap();  // decode_gray_png took a file libpng does not decode as it does
  }
  for (int v = 0; v < png.height; ++v) {
    for (int u = 0; u < png.width; ++u) {
      const int expected =
          png.bit_depth == 8 ? reference.at<uint8_t>(v, u) : reference.at<uint16_t>(v, u);
      if (png.sample(v, u) != expected) __builtin_trap();  // other samples than libpng's
    }
  }
  return 0;
}
