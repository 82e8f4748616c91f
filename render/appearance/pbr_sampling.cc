// The PBR integrator's sampling helpers (pbr_sampling.h): the stratum permutation and
// cosine-weighted hemisphere directions.
#include "render/appearance/pbr_sampling.h"

namespace rdpn::pbr {
namespace {

constexpr float kPi = 3.14159265358979f;

}  // namespace

uint32_t permute(uint32_t i, uint32_t l, uint32_t p) {
  if (l <= 1) return 0;
  uint32_t w = l - 1;
  w |= w >> 1;
  w |= w >> 2;
  w |= w >> 4;
  w |= w >> 8;
  w |= w >> 16;
  do {
    i ^= p;
    i *= 0xe170893d;
    i ^= p >> 16;
    i ^= (i & w) >> 4;
    i ^= p >> 8;
    i *= 0x0929eb3f;
    i ^= p >> 23;
    i ^= (i & w) >> 1;
    i *= 1 | p >> 27;
    i *= 0x6935fa69;
    i ^= (i & w) >> 11;
    i *= 0x74dcb303;
    i ^= (i & w) >> 2;
    i *= 0x9e501cc3;
    i ^= (i & w) >> 2;
    i *= 0xc860a3df;
    i &= w;
    i ^= i >> 5;
  } while (i >= l);
  return (i + p) % l;
}

Eigen::Vector3f cosine_direction(const Eigen::Vector3f& n, float x, float y) {
  const float r = std::sqrt(x), phi = 2.f * kPi * y;
  const float lx = r * std::cos(phi), ly = r * std::sin(phi);
  const float lz = std::sqrt(std::max(0.f, 1.f - x));
  // Orthonormal basis (Duff et al. 2017).
  const float sign = std::copysign(1.f, n.z());
  const float a = -1.f / (sign + n.z());
  const float bxy = n.x() * n.y() * a;
  const Eigen::Vector3f t(1.f + sign * n.x() * n.x() * a, sign * bxy, -sign * n.x());
  const Eigen::Vector3f bt(bxy, sign + n.y() * n.y() * a, -n.y());
  return (lx * t + ly * bt + lz * n).normalized();
}

}  // namespace rdpn::pbr
