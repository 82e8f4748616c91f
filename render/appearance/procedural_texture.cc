#include "render/appearance/procedural_texture.h"

#include <algorithm>
#include <cmath>

#include "render/util/error.h"
#include "render/util/random.h"

namespace rdpn {
namespace {

constexpr const char* kPatternNames[kProceduralPatternCount] = {"noise", "marble", "wood",
                                                                "checker", "tiles"};

// Value noise lattice: Perlin's scheme of a fixed permutation of 256 entries and a table of 256
// values, both made once from a fixed seed (so every run and machine agrees); the texture seed
// shifts the lattice and scrambles the value index. The lattice repeats every 256 cells.
struct NoiseTables {
  uint8_t perm[512];
  float value[256];
};

const NoiseTables& noise_tables() {
  static const NoiseTables tables = [] {
    NoiseTables t{};
    Rng rng(0x7E57u, 0);
    for (int i = 0; i < 256; ++i) {
      t.perm[i] = static_cast<uint8_t>(i);
      t.value[i] = static_cast<float>(rng.uniform());
    }
    for (int i = 255; i > 0; --i) std::swap(t.perm[i], t.perm[rng.uniform_int(0, i)]);
    for (int i = 0; i < 256; ++i) t.perm[256 + i] = t.perm[i];
    return t;
  }();
  return tables;
}

struct LatticeSeed {
  int sx, sy, sz;
  uint8_t scramble;
  explicit LatticeSeed(uint64_t seed) {
    const uint64_t h = mix64(seed);
    sx = static_cast<int>(h & 0xFF);
    sy = static_cast<int>((h >> 8) & 0xFF);
    sz = static_cast<int>((h >> 16) & 0xFF);
    scramble = static_cast<uint8_t>(h >> 24);
  }
};

// Lattice value in [0, 1) of integer point (i, j, k).
inline float lattice(const LatticeSeed& s, int64_t i, int64_t j, int64_t k) {
  const NoiseTables& t = noise_tables();
  const int ii = static_cast<int>((i + s.sx) & 255), jj = static_cast<int>((j + s.sy) & 255);
  const int kk = static_cast<int>((k + s.sz) & 255);
  return t.value[t.perm[t.perm[t.perm[ii] + jj] + kk] ^ s.scramble];
}

// floor() for |x| < 2^31 without a libm call (SSE2 has no rounding instruction).
inline int fast_floor(float x) {
  const int i = static_cast<int>(x);
  return i - (x < static_cast<float>(i) ? 1 : 0);
}

inline float smooth(float t) {
  return t * t * (3.f - 2.f * t);
}
inline float lerp(float a, float b, float t) {
  return a + (b - a) * t;
}

Eigen::Vector3f mix(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float t) {
  return a + (b - a) * std::clamp(t, 0.f, 1.f);
}

float noise3(const LatticeSeed& seed, const Eigen::Vector3f& p) {
  const NoiseTables& t = noise_tables();
  // Beyond +-2^30 cells the lattice index is meaningless anyway: clamp to stay defined.
  const float px = std::clamp(p.x(), -1e9f, 1e9f), py = std::clamp(p.y(), -1e9f, 1e9f),
              pz = std::clamp(p.z(), -1e9f, 1e9f);
  const int fx = fast_floor(px), fy = fast_floor(py), fz = fast_floor(pz);
  const int i = (fx + seed.sx) & 255, j = (fy + seed.sy) & 255, k = (fz + seed.sz) & 255;
  const float tx = smooth(px - static_cast<float>(fx)), ty = smooth(py - static_cast<float>(fy)),
              tz = smooth(pz - static_cast<float>(fz));
  const int a = t.perm[i], b = t.perm[i + 1];
  const int aa = t.perm[a + j], ab = t.perm[a + j + 1], ba = t.perm[b + j], bb = t.perm[b + j + 1];
  auto value = [&](int row, int kk) { return t.value[t.perm[row + kk] ^ seed.scramble]; };
  const float z0 =
      lerp(lerp(value(aa, k), value(ba, k), tx), lerp(value(ab, k), value(bb, k), tx), ty);
  const float z1 = lerp(lerp(value(aa, k + 1), value(ba, k + 1), tx),
                        lerp(value(ab, k + 1), value(bb, k + 1), tx), ty);
  return lerp(z0, z1, tz);
}

float fractal3(uint64_t seed, const Eigen::Vector3f& p, int octaves) {
  float sum = 0, amplitude = 1, norm = 0;
  Eigen::Vector3f q = p;
  for (int octave = 0; octave < octaves; ++octave) {
    sum += amplitude * noise3(LatticeSeed(seed + static_cast<uint64_t>(octave)), q);
    norm += amplitude;
    amplitude *= 0.5f;
    // Lacunarity 2 plus an offset so that octaves do not share lattice points.
    q = q * 2.f + Eigen::Vector3f(17.3f, 9.1f, 4.7f);
  }
  return norm > 0 ? sum / norm : 0.f;
}

}  // namespace

std::string pattern_name(ProceduralPattern pattern) {
  const int index = static_cast<int>(pattern);
  RDPN_CHECK(index >= 0 && index < kProceduralPatternCount) << "pattern " << index;
  return kPatternNames[index];
}

ProceduralPattern parse_pattern(const std::string& name, const std::string& where) {
  for (int index = 0; index < kProceduralPatternCount; ++index) {
    if (name == kPatternNames[index]) return static_cast<ProceduralPattern>(index);
  }
  throw_input_error(where, "pattern", "one of noise, marble, wood, checker, tiles", name);
}

float value_noise3(uint64_t seed, const Eigen::Vector3f& p) {
  return noise3(LatticeSeed(seed), p);
}

float fractal_noise3(uint64_t seed, const Eigen::Vector3f& p, int octaves) {
  return fractal3(seed, p, octaves);
}

Eigen::Vector3f evaluate(const ProceduralTexture& texture, const Eigen::Vector3f& point_mm,
                         const Eigen::Vector3f& normal_obj) {
  const float scale = texture.scale_mm > 0 ? texture.scale_mm : 1.f;
  // A seed-dependent origin, so that rings and veins are not centred on the object origin.
  const uint64_t h = mix64(texture.seed ^ 0xA0761D6478BD642Full);
  const Eigen::Vector3f origin(static_cast<float>(h & 0xFFFF) / 65536.f * 8.f - 4.f,
                               static_cast<float>((h >> 16) & 0xFFFF) / 65536.f * 8.f - 4.f,
                               static_cast<float>((h >> 32) & 0xFFFF) / 65536.f * 8.f - 4.f);
  const Eigen::Vector3f p = point_mm / scale + origin;
  switch (texture.pattern) {
    case ProceduralPattern::kNoise: {
      const float n = fractal_noise3(texture.seed, p, 3);
      return mix(texture.color_a, texture.color_b, smooth(std::clamp(1.6f * n - 0.3f, 0.f, 1.f)));
    }
    case ProceduralPattern::kMarble: {
      const float turbulence = fractal_noise3(texture.seed, p * 2.f, 3);
      const float s = std::sin(3.14159265f * (p.x() + p.y() * 0.5f) + 8.f * turbulence);
      // Thin dark veins where the sine crosses zero.
      const float v = 1.f - std::abs(s), v2 = v * v;
      const float vein = v2 * v2 * v2;
      return mix(texture.color_a, texture.color_b, vein);
    }
    case ProceduralPattern::kWood: {
      const float distortion = fractal_noise3(texture.seed, p * 0.7f, 2);
      const float radius = std::sqrt(p.y() * p.y() + p.z() * p.z()) * 1.5f + 1.5f * distortion;
      const float ring = radius - std::floor(radius);
      const float grain =
          value_noise3(texture.seed + 7, Eigen::Vector3f(p.x() * 0.05f, p.y(), p.z()) * 30.f);
      return mix(texture.color_a, texture.color_b, smooth(ring) * 0.85f + 0.15f * grain);
    }
    case ProceduralPattern::kChecker: {
      const int64_t cell = static_cast<int64_t>(std::floor(p.x())) +
                           static_cast<int64_t>(std::floor(p.y())) +
                           static_cast<int64_t>(std::floor(p.z()));
      return (cell & 1) ? texture.color_b : texture.color_a;
    }
    case ProceduralPattern::kTiles: {
      // The two axes of the face's plane: drop the dominant axis of the normal.
      const Eigen::Vector3f a = normal_obj.cwiseAbs();
      int drop = 2;
      if (a.x() >= a.y() && a.x() >= a.z()) {
        drop = 0;
      } else if (a.y() >= a.z()) {
        drop = 1;
      }
      const float s = p((drop + 1) % 3), t = p((drop + 2) % 3);
      const float fs = s - std::floor(s), ft = t - std::floor(t);
      constexpr float kGrout = 0.04f;
      if (fs < kGrout || ft < kGrout) return texture.color_b;
      // Each tile its own slight shade.
      const float shade = lattice(LatticeSeed(texture.seed), static_cast<int64_t>(std::floor(s)),
                                  static_cast<int64_t>(std::floor(t)), 0);
      const float n = value_noise3(texture.seed + 3, p * 8.f);
      return (texture.color_a * (0.85f + 0.2f * shade + 0.1f * (n - 0.5f))).cwiseMin(1.f);
    }
  }
  RDPN_CHECK(false) << "pattern " << static_cast<int>(texture.pattern);
  return texture.color_a;
}

}  // namespace rdpn
