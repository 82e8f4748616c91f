#pragma once
// Deterministic procedural textures: solid (3-D) patterns evaluated at a surface point, so they
// need no UVs and have no seams on any mesh. The point is in the instance's scaled object frame
// (scale .* X_obj, mm: the texture keeps its size on a unit mesh stretched into a floor) divided
// by ProceduralTexture::scale_mm. Every pattern is a pure function of (texture, point): same
// inputs, same colour, on any machine and thread count.
#include <Eigen/Core>
#include <cstdint>
#include <string>

namespace rdpn {

enum class ProceduralPattern : int {
  kNoise = 0,    // fractal value noise blending the two colours (plaster, concrete)
  kMarble = 1,   // turbulent sine veins
  kWood = 2,     // rings around the object-frame x axis (stripes on a floor), noise-distorted
  kChecker = 3,  // 3-D checkerboard of cells scale_mm wide
  kTiles = 4,    // square tiles (cells scale_mm wide in the two axes of the face) with grout lines
};
constexpr int kProceduralPatternCount = 5;

/// Name of a pattern ("noise", "marble", "wood", "checker", "tiles").
std::string pattern_name(ProceduralPattern pattern);
/// Parses a name as above; throws rdpn::Error naming `where` otherwise.
ProceduralPattern parse_pattern(const std::string& name, const std::string& where);

struct ProceduralTexture {
  ProceduralPattern pattern = ProceduralPattern::kNoise;
  Eigen::Vector3f color_a{0.6f, 0.6f, 0.6f};  // linear RGB in [0, 1]
  Eigen::Vector3f color_b{0.3f, 0.3f, 0.3f};  // linear RGB (veins, rings, odd cells, grout)
  float scale_mm = 100.f;                     // size of one pattern feature (cell, ring, vein)
  uint64_t seed = 0;                          // selects the noise lattice
};

/// Linear RGB albedo of `texture` at `point_mm` (scaled object frame, mm). `normal_obj` (object
/// frame, any length) picks the two in-plane axes for kTiles; the other patterns ignore it.
Eigen::Vector3f evaluate(const ProceduralTexture& texture, const Eigen::Vector3f& point_mm,
                         const Eigen::Vector3f& normal_obj = Eigen::Vector3f::UnitZ());

/// Smooth 3-D value noise in [0, 1] (trilinear with smoothstep on a hashed integer lattice).
float value_noise3(uint64_t seed, const Eigen::Vector3f& p);
/// Fractal sum of `octaves` value-noise octaves (gain 0.5, lacunarity 2), in [0, 1].
float fractal_noise3(uint64_t seed, const Eigen::Vector3f& p, int octaves);

}  // namespace rdpn
