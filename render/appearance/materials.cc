#include "render/appearance/materials.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "render/util/error.h"

namespace rdpn {

float srgb_to_linear(float value) {
  const float c = std::clamp(value, 0.f, 1.f);
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

float linear_to_srgb(float value) {
  const float c = std::clamp(value, 0.f, 1.f);
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.f / 2.4f) - 0.055f;
}

std::shared_ptr<const TextureImage> TextureImage::from_bgr8(const cv::Mat& bgr) {
  RDPN_CHECK(bgr.depth() == CV_8U &&
             (bgr.channels() == 3 || bgr.channels() == 4 || bgr.channels() == 1))
      << "texture type " << bgr.type();
  float table[256];
  for (int i = 0; i < 256; ++i) table[i] = srgb_to_linear(static_cast<float>(i) / 255.f);
  auto image = std::make_shared<TextureImage>();
  image->linear_.create(bgr.rows, bgr.cols, CV_32FC3);
  const int channels = bgr.channels();
  for (int y = 0; y < bgr.rows; ++y) {
    const uint8_t* in = bgr.ptr<uint8_t>(y);
    auto* out = image->linear_.ptr<cv::Vec3f>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const uint8_t* px = in + static_cast<size_t>(x) * channels;
      if (channels == 1) {
        out[x] = cv::Vec3f(table[px[0]], table[px[0]], table[px[0]]);
      } else {
        out[x] = cv::Vec3f(table[px[2]], table[px[1]], table[px[0]]);  // RGB
      }
    }
  }
  return image;
}

namespace {

cv::Mat to_8bit(const cv::Mat& image) {
  if (image.depth() == CV_8U) return image;
  cv::Mat converted;
  // 16-bit images: scale to 8 bits; float images: assume [0, 1].
  const double scale = image.depth() == CV_16U ? 1.0 / 257.0 : 255.0;
  image.convertTo(converted, CV_8U, scale);
  return converted;
}

}  // namespace

std::shared_ptr<const TextureImage> TextureImage::load(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) {
    throw_input_error(file.string(), "", "a texture image", "no such file");
  }
  const cv::Mat image = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  if (image.empty()) {
    throw_input_error(file.string(), "", "an image OpenCV can read", "unreadable data");
  }
  return from_bgr8(to_8bit(image));
}

std::shared_ptr<const TextureImage> TextureImage::decode(const std::string& bytes,
                                                         const std::string& where) {
  const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data()));
  const cv::Mat image = cv::imdecode(buffer, cv::IMREAD_UNCHANGED);
  if (image.empty()) {
    throw_input_error(where, "embedded texture", "a PNG or JPEG image", "undecodable data");
  }
  return from_bgr8(to_8bit(image));
}

Eigen::Vector3f TextureImage::sample(float s, float t) const {
  const int w = linear_.cols, h = linear_.rows;
  // Texel centres at (i + 0.5) / w; t = 0 is the bottom row.
  const float x = s * static_cast<float>(w) - 0.5f;
  const float y = (1.f - t) * static_cast<float>(h) - 0.5f;
  if (!std::isfinite(x) || !std::isfinite(y)) return {0.f, 0.f, 0.f};
  const float fx = std::floor(x), fy = std::floor(y);
  const float ax = x - fx, ay = y - fy;
  auto wrap = [](int64_t i, int n) {
    const int64_t m = i % n;
    return static_cast<int>(m < 0 ? m + n : m);
  };
  const int x0 = wrap(static_cast<int64_t>(fx), w), x1 = wrap(static_cast<int64_t>(fx) + 1, w);
  const int y0 = wrap(static_cast<int64_t>(fy), h), y1 = wrap(static_cast<int64_t>(fy) + 1, h);
  const cv::Vec3f& c00 = linear_.at<cv::Vec3f>(y0, x0);
  const cv::Vec3f& c10 = linear_.at<cv::Vec3f>(y0, x1);
  const cv::Vec3f& c01 = linear_.at<cv::Vec3f>(y1, x0);
  const cv::Vec3f& c11 = linear_.at<cv::Vec3f>(y1, x1);
  const cv::Vec3f c = (c00 * (1 - ax) + c10 * ax) * (1 - ay) + (c01 * (1 - ax) + c11 * ax) * ay;
  return {c[0], c[1], c[2]};
}

std::shared_ptr<const TextureImage> TextureCache::get(const std::filesystem::path& file) {
  const std::string key = file.lexically_normal().string();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto found = images_.find(key);
    if (found != images_.end()) return found->second;
  }
  // Load outside the lock; a concurrent load of the same file keeps the first one stored.
  auto image = TextureImage::load(file);
  std::lock_guard<std::mutex> lock(mutex_);
  return images_.emplace(key, std::move(image)).first->second;
}

std::vector<std::shared_ptr<const TextureImage>> load_texture_folder(
    const std::filesystem::path& folder) {
  if (!std::filesystem::is_directory(folder)) {
    throw_input_error(folder.string(), "", "a folder of texture images", "no such folder");
  }
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    if (!entry.is_regular_file()) continue;
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" ||
        ext == ".tiff") {
      files.push_back(entry.path());
    }
  }
  if (files.empty()) {
    throw_input_error(folder.string(), "", "at least one png/jpg/bmp/tif image", "none");
  }
  std::sort(files.begin(), files.end());
  std::vector<std::shared_ptr<const TextureImage>> images;
  images.reserve(files.size());
  for (const auto& file : files) images.push_back(TextureImage::load(file));
  return images;
}

namespace {

float uniform_in(Rng& rng, float lo, float hi) {
  return static_cast<float>(rng.uniform(lo, hi));
}

// HSV (h in [0, 1)) to linear RGB, treating the HSV colour as a display value.
Eigen::Vector3f hsv_to_linear(float h, float s, float v) {
  const float h6 = (h - std::floor(h)) * 6.f;
  const int sector = static_cast<int>(h6) % 6;
  const float f = h6 - std::floor(h6);
  const float p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  Eigen::Vector3f rgb;
  switch (sector) {
    case 0:
      rgb = {v, t, p};
      break;
    case 1:
      rgb = {q, v, p};
      break;
    case 2:
      rgb = {p, v, t};
      break;
    case 3:
      rgb = {p, q, v};
      break;
    case 4:
      rgb = {t, p, v};
      break;
    default:
      rgb = {v, p, q};
      break;
  }
  return {srgb_to_linear(rgb.x()), srgb_to_linear(rgb.y()), srgb_to_linear(rgb.z())};
}

void sample_brdf(Rng& rng, const MaterialRanges& ranges, Material& material) {
  material.roughness = uniform_in(rng, ranges.roughness_lo, ranges.roughness_hi);
  material.metallic = uniform_in(rng, ranges.metallic_lo, ranges.metallic_hi);
  material.specular = uniform_in(rng, ranges.specular_lo, ranges.specular_hi);
}

}  // namespace

Material sample_object_material(Rng& rng, const MaterialRanges& ranges) {
  Material material;
  material.albedo = AlbedoSource::kMesh;
  sample_brdf(rng, ranges, material);
  for (int c = 0; c < 3; ++c) {
    material.tint(c) = 1.f + uniform_in(rng, -ranges.tint_jitter, ranges.tint_jitter);
  }
  return material;
}

Material sample_surface_material(Rng& rng, const MaterialRanges& ranges,
                                 const std::vector<std::shared_ptr<const TextureImage>>& images) {
  Material material;
  sample_brdf(rng, ranges, material);
  // Surfaces are mostly dielectric: halve the metallic draw.
  material.metallic *= 0.5f;
  const float choose = static_cast<float>(rng.uniform());
  const float scale =
      std::exp(uniform_in(rng, std::log(ranges.scale_lo_mm), std::log(ranges.scale_hi_mm)));
  // Draw the procedural parameters in any case, so that the number of draws is fixed.
  ProceduralTexture& texture = material.procedural;
  if (ranges.patterns.empty()) {
    texture.pattern =
        static_cast<ProceduralPattern>(rng.uniform_int(0, kProceduralPatternCount - 1));
  } else {
    const int count = static_cast<int>(ranges.patterns.size());
    texture.pattern = ranges.patterns[rng.uniform_int(0, count - 1)];
  }
  const float hue = static_cast<float>(rng.uniform());
  const float saturation = uniform_in(rng, 0.f, 0.7f);
  const float value = uniform_in(rng, ranges.value_lo, ranges.value_hi);
  const float hue_b = hue + uniform_in(rng, -0.1f, 0.1f);
  const float value_b = std::clamp(value * uniform_in(rng, 0.3f, 0.8f), 0.f, 1.f);
  texture.color_a = hsv_to_linear(hue, saturation, value);
  texture.color_b = hsv_to_linear(hue_b, saturation, value_b);
  texture.scale_mm = scale;
  texture.seed = rng.next();
  const int image_index =
      images.empty() ? 0 : rng.uniform_int(0, static_cast<int>(images.size()) - 1);
  if (!images.empty() && choose < ranges.image_probability) {
    material.albedo = AlbedoSource::kImage;
    material.image = images[image_index];
    material.image_scale_mm = 2.f * scale;
  } else {
    material.albedo = AlbedoSource::kProcedural;
  }
  material.base_color = texture.color_a;
  return material;
}

}  // namespace rdpn
