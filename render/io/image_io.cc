#include "render/io/image_io.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "render/io/codec/byte_runs.h"
#include "render/io/codec/png_deflate.h"
#include "render/io/codec/png_gray.h"
#include "render/util/atomic_file.h"
#include "render/util/error.h"

namespace rdpn {
namespace fs = std::filesystem;

namespace {

std::string describe_mat(const cv::Mat& image) {
  std::ostringstream out;
  out << image.cols << " x " << image.rows << ", " << image.channels() << " channel(s) of ";
  switch (image.depth()) {
    case CV_8U:
      out << "uint8";
      break;
    case CV_16U:
      out << "uint16";
      break;
    case CV_32F:
      out << "float32";
      break;
    default:
      out << "OpenCV depth " << image.depth();
  }
  return out.str();
}

/// A decoded grayscale PNG as OpenCV's imdecode(IMREAD_UNCHANGED) gives it: CV_8UC1 or
/// CV_16UC1 (host byte order), width x height.
cv::Mat gray_png_to_mat(const GrayPng& png) {
  cv::Mat image(png.height, png.width, png.bit_depth == 8 ? CV_8UC1 : CV_16UC1);
  for (int v = 0; v < png.height; ++v) {
    const uint8_t* in = png.row(v);
    if (png.bit_depth == 8) {
      std::memcpy(image.ptr<uint8_t>(v), in, static_cast<size_t>(png.width));
      continue;
    }
    uint16_t* out = image.ptr<uint16_t>(v);
    for (int u = 0; u < png.width; ++u) {
      out[u] = static_cast<uint16_t>((in[2 * u] << 8) | in[2 * u + 1]);
    }
  }
  return image;
}

std::string format_depth(double value) {
  std::ostringstream out;
  out.precision(10);
  out << value;
  return out.str();
}

// --- a fast PNG encoder for masks ------------------------------------------------------------
//
// Masks (8-bit, one channel, long runs of 0 and 255) are most of the files of a dataset. They are
// written here without libpng or zlib: every row with filter type 0, and the zlib stream one
// fixed-Huffman deflate block of literals and distance-1 matches (run-length coding), the
// checksums computed along. A valid PNG (RFC 2083, RFC 1950, RFC 1951) that any decoder reads;
// images with many runs (not masks) go to OpenCV instead.

/// Fixed-Huffman deflate of a byte stream fed in pieces, as literals and distance-1 matches.
class RunDeflater {
 public:
  explicit RunDeflater(std::string& out) : out_(out) {
    put(1, 1);  // BFINAL
    put(1, 2);  // BTYPE = 01: fixed Huffman
  }

  /// Adds p[0, n); returns false once more than `max_runs` literals were needed.
  bool feed(const uint8_t* p, size_t n, size_t max_runs) {
    size_t i = 0;
    while (i < n) {
      if (have_previous_ && p[i] == previous_) {
        const size_t run = run_length(p + i, n - i, previous_);
        pending_ += run;
        i += run;
        continue;
      }
      flush_run();
      literal(p[i]);
      previous_ = p[i];
      have_previous_ = true;
      ++i;
      if (++literals_ > max_runs) return false;
    }
    return true;
  }

  /// The same as feed() of n zero bytes, without reading them.
  bool feed_zeros(size_t n, size_t max_runs) {
    if (n == 0) return true;
    if (have_previous_ && previous_ == 0) {
      pending_ += n;
      return true;
    }
    flush_run();
    literal(0);
    previous_ = 0;
    have_previous_ = true;
    pending_ += n - 1;
    return ++literals_ <= max_runs;
  }

  /// Ends the block and appends the zlib checksum of everything fed.
  void finish() {
    flush_run();
    put_code(0, 7);  // end of block: symbol 256, code 0000000
    while (count_ > 0) {
      out_.push_back(static_cast<char>(bits_ & 0xff));
      bits_ >>= 8;
      count_ = count_ > 8 ? count_ - 8 : 0;
    }
    const uint32_t adler = static_cast<uint32_t>(((s2_ % kAdlerBase) << 16) | (s1_ % kAdlerBase));
    for (int shift = 24; shift >= 0; shift -= 8) out_.push_back(static_cast<char>(adler >> shift));
  }

 private:
  void put(uint32_t value, int count) {  // LSB first
    bits_ |= static_cast<uint64_t>(value) << count_;
    count_ += count;
    while (count_ >= 8) {
      out_.push_back(static_cast<char>(bits_ & 0xff));
      bits_ >>= 8;
      count_ -= 8;
    }
  }
  void put_code(uint32_t code, int length) {  // Huffman codes go most significant bit first
    uint32_t reversed = 0;
    for (int bit = 0; bit < length; ++bit) reversed |= ((code >> bit) & 1) << (length - 1 - bit);
    put(reversed, length);
  }
  void put_symbol(int symbol) {  // the fixed literal/length code (RFC 1951 section 3.2.6)
    if (symbol < 144) {
      put_code(0x30 + symbol, 8);
    } else if (symbol < 256) {
      put_code(0x190 + (symbol - 144), 9);
    } else if (symbol < 280) {
      put_code(symbol - 256, 7);
    } else {
      put_code(0xC0 + (symbol - 280), 8);
    }
  }
  void literal(uint8_t byte) {
    put_symbol(byte);
    s1_ = (s1_ + byte) % kAdlerBase;
    s2_ = (s2_ + s1_) % kAdlerBase;
  }
  void match(int length) {  // distance 1
    static constexpr int kBase[29] = {3,  4,  5,  6,   7,   8,   9,   10,  11, 13,
                                      15, 17, 19, 23,  27,  31,  35,  43,  51, 59,
                                      67, 83, 99, 115, 131, 163, 195, 227, 258};
    static constexpr int kExtra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                       2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
    int code = 28;
    while (kBase[code] > length) --code;
    put_symbol(257 + code);
    if (kExtra[code]) put(static_cast<uint32_t>(length - kBase[code]), kExtra[code]);
    put(0, 5);  // distance code 0 (distance 1), fixed 5-bit code 00000
  }
  /// Emits the bytes equal to previous_ that were seen since the last literal.
  void flush_run() {
    size_t run = pending_;
    if (run == 0) return;
    pending_ = 0;
    // Adler-32 of `run` bytes of previous_, in closed form.
    const uint64_t value = previous_;
    adler32_add_run(s1_, s2_, value, run);
    while (run >= 3) {
      size_t length = std::min<size_t>(run, 258);
      if (run > 258 && run - 258 < 3) length = run - 3;
      match(static_cast<int>(length));
      run -= length;
    }
    for (; run > 0; --run) put_symbol(previous_);
  }

  std::string& out_;
  uint64_t bits_ = 0;
  int count_ = 0;
  uint64_t s1_ = 1, s2_ = 0;
  uint8_t previous_ = 0;
  bool have_previous_ = false;
  size_t pending_ = 0;
  size_t literals_ = 0;
};

/// PNG of an 8-bit single-channel image made of runs, which is 0 outside `box` (inside the
/// image; only the pixels in it are read); false (nothing usable in `png`) when the image has
/// more runs than pixels / 16 (then OpenCV's encoder does better).
bool encode_run_png(const cv::Mat& image, const cv::Rect& box, std::string& png) {
  const size_t max_runs = static_cast<size_t>(image.cols) * image.rows / 16 + 64;
  std::string stream;
  stream.push_back(static_cast<char>(0x78));  // zlib: deflate, 32 KiB window
  stream.push_back(static_cast<char>(0x01));  // (0x7801 % 31 == 0), no dictionary
  RunDeflater deflater(stream);
  const size_t cols = static_cast<size_t>(image.cols);
  const size_t u0 = static_cast<size_t>(box.x), u1 = static_cast<size_t>(box.x + box.width);
  for (int v = 0; v < image.rows; ++v) {
    // Filter type 0, then the row.
    if (box.empty() || v < box.y || v >= box.y + box.height) {
      if (!deflater.feed_zeros(1 + cols, max_runs)) return false;
      continue;
    }
    if (!deflater.feed_zeros(1 + u0, max_runs) ||
        !deflater.feed(image.ptr<uint8_t>(v) + u0, u1 - u0, max_runs) ||
        !deflater.feed_zeros(cols - u1, max_runs)) {
      return false;
    }
  }
  deflater.finish();
  png.assign("\x89PNG\r\n\x1a\n", 8);
  std::string header;
  append_be32(header, static_cast<uint32_t>(image.cols));
  append_be32(header, static_cast<uint32_t>(image.rows));
  header.push_back(8);  // bit depth
  header.push_back(0);  // colour type: grey
  header.push_back(0);  // compression: deflate
  header.push_back(0);  // filter method 0
  header.push_back(0);  // no interlace
  append_png_chunk(png, "IHDR", header);
  append_png_chunk(png, "IDAT", stream);
  append_png_chunk(png, "IEND", "");
  return true;
}

}  // namespace

cv::Mat depth_to_png16(const std::vector<float>& depth_mm, int width, int height,
                       double depth_scale, const std::string& where) {
  RDPN_CHECK(width >= 0 && height >= 0) << width << " x " << height;
  RDPN_CHECK(depth_mm.size() == static_cast<size_t>(width) * height)
      << depth_mm.size() << " depths for " << width << " x " << height;
  if (!(depth_scale > 0) || !std::isfinite(depth_scale)) {
    throw_input_error(where, "depth_scale", "a positive number", format_depth(depth_scale));
  }
  cv::Mat png(height, width, CV_16UC1);
  const double max_value = std::numeric_limits<uint16_t>::max();
  for (int v = 0; v < height; ++v) {
    uint16_t* row = png.ptr<uint16_t>(v);
    for (int u = 0; u < width; ++u) {
      const float depth = depth_mm[static_cast<size_t>(v) * width + u];
      // Round half away from zero (std::round), as the design asks.
      const double value = std::round(static_cast<double>(depth) / depth_scale);
      if (!(value >= 0 && value <= max_value)) {
        throw_input_error(where,
                          "depth at pixel (" + std::to_string(u) + ", " + std::to_string(v) + ")",
                          "0 to " + format_depth(max_value * depth_scale) +
                              " mm (uint16 at depth_scale " + format_depth(depth_scale) + ")",
                          format_depth(depth) + " mm");
      }
      row[u] = static_cast<uint16_t>(value);
    }
  }
  return png;
}

void zero_image(cv::Mat& image, int rows, int cols, int type) {
  const bool reusable = image.rows == rows && image.cols == cols && image.type() == type &&
                        image.isContinuous() && image.u != nullptr && image.u->refcount == 1;
  if (reusable) {
    image.setTo(0);
  } else {
    image = cv::Mat::zeros(rows, cols, type);
  }
}

void write_image(const fs::path& file, const cv::Mat& image) {
  if (image.empty()) throw_input_error(file.string(), "", "a non-empty image", "an empty image");
  if (image.depth() != CV_8U && image.depth() != CV_16U) {
    throw_input_error(file.string(), "", "an 8-bit or 16-bit image", describe_mat(image));
  }
  const std::string ext = file.extension().string();
  if ((ext == ".jpg" || ext == ".jpeg") && image.depth() != CV_8U) {
    // OpenCV would silently convert to 8 bits; say so instead.
    throw_input_error(file.string(), "", "an 8-bit image for JPEG", describe_mat(image));
  }
  if (ext == ".png" && image.type() == CV_8UC1) {
    std::string png;
    if (encode_run_png(image, cv::Rect(0, 0, image.cols, image.rows), png)) {
      write_file_atomic(file, png);
      return;
    }
  }
  if (ext == ".png" &&
      (image.type() == CV_8UC1 || image.type() == CV_8UC3 || image.type() == CV_16UC1)) {
    const PngPixels layout = image.type() == CV_8UC3    ? PngPixels::kBgr8
                             : image.type() == CV_16UC1 ? PngPixels::kGrey16
                                                        : PngPixels::kGrey8;
    write_file_atomic(
        file, encode_png_deflate(image.data, image.cols, image.rows, image.step[0], layout));
    return;
  }
  std::vector<uchar> bytes;
  try {
    if (!cv::imencode(ext, image, bytes)) {
      throw_input_error(file.string(), "", "an image OpenCV can encode as " + ext,
                        describe_mat(image));
    }
  } catch (const cv::Exception& error) {
    throw_input_error(file.string(), "", "an image format OpenCV can write (.png, .jpg)",
                      "\"" + ext + "\" for " + describe_mat(image) + " (" + error.what() + ")");
  }
  write_file_atomic(file,
                    std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void write_mask_png(const fs::path& file, const cv::Mat& mask, const cv::Rect& box) {
  if (mask.type() == CV_8UC1 && file.extension() == ".png") {
    std::string png;
    if (encode_run_png(mask, box & cv::Rect(0, 0, mask.cols, mask.rows), png)) {
      write_file_atomic(file, png);
      return;
    }
  }
  write_image(file, mask);
}

cv::Mat read_image(const fs::path& file) {
  return decode_image(file, read_file(file));
}

cv::Mat decode_image(const fs::path& file, const std::string& bytes) {
  GrayPng png;
  std::string problem;
  const auto* data = reinterpret_cast<const uint8_t*>(bytes.data());
  if (decode_gray_png(data, bytes.size(), png, &problem)) return gray_png_to_mat(png);
  // OpenCV gives any buffer with "DICM" at byte 128 (a DICOM preamble) to GDCM, whatever its first
  // bytes say, and GDCM 3.0 aborts (an assert) on some of them: no image read here is DICOM.
  constexpr size_t kDicomMagicAt = 128;
  if (bytes.size() >= kDicomMagicAt + 4 && bytes.compare(kDicomMagicAt, 4, "DICM") == 0) {
    throw_input_error(file.string(), "", "a PNG, JPEG or another image OpenCV decodes",
                      "a DICOM file (\"DICM\" at byte 128)");
  }
  cv::Mat image;
  try {
    const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1,
                         const_cast<char*>(bytes.data()));
    if (!bytes.empty()) image = cv::imdecode(buffer, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& error) {
    throw_input_error(file.string(), "", "an image OpenCV can decode", error.what());
  }
  if (image.empty()) {
    throw_input_error(file.string(), "", "an image OpenCV can decode",
                      std::to_string(bytes.size()) + " bytes it cannot decode" +
                          (problem.empty() ? "" : " (PNG: " + problem + ")"));
  }
  return image;
}

std::vector<float> read_depth_mm(const fs::path& file, double depth_scale, int expected_width,
                                 int expected_height) {
  if (!(depth_scale > 0) || !std::isfinite(depth_scale)) {
    throw_input_error(file.string(), "depth_scale", "a positive number", format_depth(depth_scale));
  }
  const cv::Mat image = read_image(file);
  if (image.type() != CV_16UC1) {
    throw_input_error(file.string(), "", "a single-channel uint16 depth image",
                      describe_mat(image));
  }
  if (image.cols != expected_width || image.rows != expected_height) {
    throw_input_error(file.string(), "size",
                      std::to_string(expected_width) + " x " + std::to_string(expected_height),
                      std::to_string(image.cols) + " x " + std::to_string(image.rows));
  }
  std::vector<float> depth(static_cast<size_t>(image.cols) * image.rows);
  for (int v = 0; v < image.rows; ++v) {
    const uint16_t* row = image.ptr<uint16_t>(v);
    for (int u = 0; u < image.cols; ++u) {
      depth[static_cast<size_t>(v) * image.cols + u] =
          static_cast<float>(static_cast<double>(row[u]) * depth_scale);
    }
  }
  return depth;
}

}  // namespace rdpn
