#pragma once
// Point sets with known geometry for the rigid-fit and depth-fit tests.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "render/util/random.h"

namespace rdpn::train {

/// `n` points on the surface of two boxes (object frame, mm): a slab 120 x 60 x 30 and a block
/// 30 x 30 x 25 on one corner of its top, drawn from Rng(seed, 1). No symmetry; a surface (ICP
/// needs one: a filled cloud has a nearby point everywhere inside).
inline std::vector<Eigen::Vector3d> two_box_surface(int n, uint64_t seed) {
  Rng rng(seed, 1);
  const Eigen::Vector3d lo[2] = {{-60, -30, -15}, {30, -30, 15}},
                        hi[2] = {{60, 30, 15}, {60, 0, 40}};
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) {
    const int box = rng.uniform() < 0.8 ? 0 : 1, axis = rng.uniform_int(0, 2);
    Eigen::Vector3d p;
    for (int c = 0; c < 3; ++c) p[c] = rng.uniform(lo[box][c], hi[box][c]);
    p[axis] = rng.uniform() < 0.5 ? lo[box][axis] : hi[box][axis];
    points.push_back(p);
  }
  return points;
}

}  // namespace rdpn::train
