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

namespace {

uint32_t reverse_bits(uint32_t x) {
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0F0F0F0Fu) | ((x & 0x0F0F0F0Fu) << 4);
  x = ((x >> 8) & 0x00FF00FFu) | ((x & 0x00FF00FFu) << 8);
  return (x >> 16) | (x << 16);
}

// Laine and Karras' permutation (as improved by Burley): a nested uniform scramble of the
// bit-reversed value.
uint32_t laine_karras(uint32_t x, uint32_t seed) {
  x += seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return x;
}

uint32_t owen_scramble(uint32_t x, uint32_t seed) {
  return reverse_bits(laine_karras(reverse_bits(x), seed));
}

// Sobol's second dimension (the first is the bit-reversed index), bit-reversed: with the
// direction numbers reversed (v = 1, then v ^= v << 1 for v = 2^31, then v ^= v >> 1), so that
// reverse_bits(sobol_second_reversed(i)) is the dimension itself.
uint32_t sobol_second_reversed(uint32_t index) {
  uint32_t x = 0;
  for (uint32_t v = 1u; index != 0; index >>= 1, v ^= v << 1) {
    if (index & 1u) x ^= v;
  }
  return x;
}

// An independent seed per stream of a point (Wellons' lowbias32 of the pair).
uint32_t seed_of(uint32_t seed, uint32_t stream) {
  uint32_t h = seed ^ (stream * 0x9E3779B9u);
  h ^= h >> 16;
  h *= 0x7feb352du;
  h ^= h >> 15;
  h *= 0x846ca68bu;
  h ^= h >> 16;
  return h;
}

}  // namespace

void progressive_point(uint32_t index, uint32_t seed, float& x, float& y) {
  const uint32_t shuffled = owen_scramble(index, seed_of(seed, 0));
  // owen_scramble(reverse_bits(shuffled)) and owen_scramble(sobol_second(shuffled)), with the
  // reversals that cancel left out.
  const uint32_t sx = reverse_bits(laine_karras(shuffled, seed_of(seed, 1)));
  const uint32_t sy = reverse_bits(laine_karras(sobol_second_reversed(shuffled), seed_of(seed, 2)));
  // The top 24 bits: exact in float and below 1.
  x = static_cast<float>(sx >> 8) * 0x1.0p-24f;
  y = static_cast<float>(sy >> 8) * 0x1.0p-24f;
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
