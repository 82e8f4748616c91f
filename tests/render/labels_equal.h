#pragma once
// Bit-for-bit comparison of two label images (every map, its bytes), for the tests.
#include <cstring>

#include "render/io/label_file.h"

namespace rdpn::test {

/// True when both images have the same size and every map holds the same bytes (an empty
/// residual map equals only an empty one).
inline bool labels_equal(const LabelImage& a, const LabelImage& b) {
  auto same = [](const auto& x, const auto& y) {
    return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * 4) == 0;
  };
  return a.width == b.width && a.height == b.height && same(a.instance, b.instance) &&
         same(a.depth_mm, b.depth_mm) && same(a.obj_x, b.obj_x) && same(a.obj_y, b.obj_y) &&
         same(a.obj_z, b.obj_z) && same(a.region, b.region) && same(a.res_x, b.res_x) &&
         same(a.res_y, b.res_y) && same(a.res_z, b.res_z);
}

}  // namespace rdpn::test
