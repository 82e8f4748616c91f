#pragma once
// Materials of the PBR renderer (pbr_renderer.h): one per scene index of a frame (ground-truth
// instances first, then extras, the order of LabelRenderer::frame_scene), each a base colour
// source plus GGX/Lambert parameters; random sampling of them from a scene's Rng; texture images
// loaded once and shared.
//
// Colours are linear RGB in [0, 1]. Image files and 8-bit vertex colours are display (sRGB)
// values and are converted to linear when read.
#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <string>
#include <unordered_map>
#include <vector>

#include "render/appearance/procedural_texture.h"
#include "render/util/random.h"

namespace rdpn {

/// A texture image in linear RGB (CV_32FC3, RGB order), sampled bilinearly with wrap-around.
/// (s, t) are texture coordinates as assimp gives them: s to the right, t = 0 at the image
/// bottom, 1 at the top.
class TextureImage {
 public:
  /// Reads an image file (any format cv::imread reads) and converts sRGB to linear. Throws
  /// rdpn::Error naming the file when it is missing or unreadable.
  static std::shared_ptr<const TextureImage> load(const std::filesystem::path& file);
  /// From encoded bytes (PNG/JPEG, e.g. TriangleMesh::embedded_texture); `where` names it in
  /// errors.
  static std::shared_ptr<const TextureImage> decode(const std::string& bytes,
                                                    const std::string& where);
  /// From an 8-bit BGR or BGRA image (display values).
  static std::shared_ptr<const TextureImage> from_bgr8(const cv::Mat& bgr);

  Eigen::Vector3f sample(float s, float t) const;
  int width() const { return linear_.cols; }
  int height() const { return linear_.rows; }

 private:
  cv::Mat linear_;  // CV_32FC3, RGB
};

/// Thread-safe cache: each file is read once per process, later calls return the same image.
class TextureCache {
 public:
  std::shared_ptr<const TextureImage> get(const std::filesystem::path& file);

 private:
  std::mutex mutex_;
  std::unordered_map<std::string, std::shared_ptr<const TextureImage>> images_;
};

/// Every image file (png, jpg, jpeg, bmp, tif, tiff, exr excluded) of `folder`, sorted by name,
/// loaded. Throws rdpn::Error naming the folder when it is missing or holds no image.
std::vector<std::shared_ptr<const TextureImage>> load_texture_folder(
    const std::filesystem::path& folder);

/// Where a material's base colour comes from.
enum class AlbedoSource : int {
  kMesh = 0,        // the mesh's own texture (with UVs), else its vertex colours, else base_color;
                    // multiplied by `tint`
  kConstant = 1,    // base_color
  kProcedural = 2,  // procedural (solid texture on the scaled object-frame point)
  kImage = 3,       // image, tiled every image_scale_mm over the face's two dominant axes
};

struct Material {
  AlbedoSource albedo = AlbedoSource::kMesh;
  Eigen::Vector3f base_color{0.7f, 0.7f, 0.7f};  // linear RGB (kConstant; kMesh fallback)
  Eigen::Vector3f tint{1.f, 1.f, 1.f};           // multiplies the kMesh colour
  ProceduralTexture procedural;                  // kProcedural
  std::shared_ptr<const TextureImage> image;     // kImage (required then)
  float image_scale_mm = 500.f;                  // kImage: size of one image repeat, mm

  float roughness = 0.5f;  // perceptual roughness in [0, 1]; GGX alpha = roughness^2
  float metallic = 0.f;    // 0 dielectric, 1 metal (the base colour becomes the specular colour)
  float specular = 0.5f;   // dielectric specular level: F0 = 0.08 * specular (0.5 -> 4 %)
  Eigen::Vector3f emission{0.f, 0.f, 0.f};  // emitted radiance (same units as Lighting), linear
};

/// Ranges of the random parameters (uniform within [lo, hi]).
struct MaterialRanges {
  float roughness_lo = 0.2f, roughness_hi = 0.9f;
  float metallic_lo = 0.f, metallic_hi = 0.3f;
  float specular_lo = 0.3f, specular_hi = 0.7f;
  float tint_jitter = 0.1f;  // objects: tint = 1 + uniform(-j, j) per channel
  // Surfaces (floor, walls): probability of a user image (when images are given) instead of a
  // procedural texture; procedural colours are drawn in HSV with value in [value_lo, value_hi].
  float image_probability = 0.5f;
  float value_lo = 0.15f, value_hi = 0.85f;
  float scale_lo_mm = 30.f, scale_hi_mm = 400.f;  // procedural feature / image repeat size
  // Procedural patterns surfaces draw from (uniformly); empty: all of them.
  std::vector<ProceduralPattern> patterns;
};

/// A model's material: its own colours or texture (kMesh) with random roughness, metallic,
/// specular and tint. Uses a fixed number of draws from `rng`.
Material sample_object_material(Rng& rng, const MaterialRanges& ranges = {});

/// A floor / wall / distractor material: a random procedural texture (pattern, two colours,
/// scale, seed), or with probability image_probability one of `images` (when non-empty) tiled
/// at a random scale; random roughness, metallic, specular.
Material sample_surface_material(
    Rng& rng, const MaterialRanges& ranges = {},
    const std::vector<std::shared_ptr<const TextureImage>>& images = {});

/// sRGB display value in [0, 1] to linear, and back.
float srgb_to_linear(float value);
float linear_to_srgb(float value);

}  // namespace rdpn
