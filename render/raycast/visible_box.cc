#include "render/raycast/visible_box.h"

#include <algorithm>
#include <vector>

#include "render/raycast/label_renderer.h"
#include "render/util/error.h"

namespace rdpn {

cv::Rect visible_box(const FrameScene& scene, const Intrinsics& camera, const PixelRect& rect,
                     int instance) {
  if (rect.empty()) return {};
  RDPN_CHECK(rect.u0 % 4 == 0 && rect.v0 % 4 == 0) << "rect at " << rect.u0 << ", " << rect.v0;
  const Intrinsics window = window_camera(camera, rect);
  const PixelRect local{0, 0, rect.width(), rect.height()};
  const int w = rect.width(), h = rect.height();
  const int per_row = trace_blocks_per_row(local), bands = trace_blocks_per_column(local);
  std::vector<RayHit> hits(static_cast<size_t>(w) * h);  // instance -1 where not traced
  std::vector<uint8_t> traced(static_cast<size_t>(per_row) * bands, 0), wanted(traced.size());
  std::vector<size_t> marked;  // the entries of `wanted` set for the trace in progress
  // Traces the blocks [bu0, bu1) x [bv0, bv1) not traced yet; `wanted` is all 0 again after.
  const auto trace = [&](int bu0, int bu1, int bv0, int bv1) {
    marked.clear();
    for (int bv = bv0; bv < bv1; ++bv) {
      for (int bu = bu0; bu < bu1; ++bu) {
        const size_t i = static_cast<size_t>(bv) * per_row + bu;
        if (traced[i]) continue;
        traced[i] = wanted[i] = 1;
        marked.push_back(i);
      }
    }
    if (marked.empty()) return;
    scene.trace_blocks(window, local, hits.data(), wanted.data());
    for (const size_t i : marked) wanted[i] = 0;
  };
  const auto seen = [&](int u, int v) {
    return hits[static_cast<size_t>(v) * w + u].instance == instance;
  };
  int v0 = -1, v1 = -1, u0 = -1, u1 = -1;
  const auto row_seen = [&](int v) {
    for (int u = 0; u < w; ++u)
      if (seen(u, v)) return true;
    return false;
  };
  const auto column_seen = [&](int u) {
    for (int v = v0; v <= v1; ++v)
      if (seen(u, v)) return true;
    return false;
  };
  for (int bv = 0; bv < bands && v0 < 0; ++bv) {
    trace(0, per_row, bv, bv + 1);
    for (int v = 4 * bv; v < std::min(4 * bv + 4, h) && v0 < 0; ++v)
      if (row_seen(v)) v0 = v;
  }
  if (v0 < 0) return {};
  for (int bv = bands - 1; bv >= v0 / 4 && v1 < 0; --bv) {
    trace(0, per_row, bv, bv + 1);
    for (int v = std::min(4 * bv + 3, h - 1); v >= 4 * bv && v1 < 0; --v)
      if (row_seen(v)) v1 = v;
  }
  for (int bu = 0; bu < per_row && u0 < 0; ++bu) {
    trace(bu, bu + 1, v0 / 4, v1 / 4 + 1);
    for (int u = 4 * bu; u < std::min(4 * bu + 4, w) && u0 < 0; ++u)
      if (column_seen(u)) u0 = u;
  }
  for (int bu = per_row - 1; bu >= u0 / 4 && u1 < 0; --bu) {
    trace(bu, bu + 1, v0 / 4, v1 / 4 + 1);
    for (int u = std::min(4 * bu + 3, w - 1); u >= 4 * bu && u1 < 0; --u)
      if (column_seen(u)) u1 = u;
  }
  return {rect.u0 + u0, rect.v0 + v0, u1 - u0 + 1, v1 - v0 + 1};
}

}  // namespace rdpn
