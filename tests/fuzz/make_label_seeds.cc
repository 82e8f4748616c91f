// Writes the seed corpus of fuzz_label_exr (tests/fuzz/corpus/label_exr/) into the folder given as
// the only argument: small label files as write_label_exr writes them. Run once by hand:
//   build-fuzz/tests/fuzz/rdpn_fuzz_label_seeds tests/fuzz/corpus/label_exr
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "render/io/label_file.h"

namespace {

// Pixels inside [u0, u1) x [v0, v1) belong to instance 1, the rest is background.
rdpn::LabelImage labels(int width, int height, int u0, int u1, int v0, int v1) {
  rdpn::LabelImage image;
  image.resize(width, height);
  for (int v = v0; v < v1; ++v) {
    for (int u = u0; u < u1; ++u) {
      const size_t i = static_cast<size_t>(v) * width + u;
      image.instance[i] = 1;
      image.depth_mm[i] = 500.0f + u;
      image.obj_x[i] = 1.5f * u;
      image.obj_y[i] = -2.0f * v;
      image.obj_z[i] = 3.25f;
      image.region[i] = 1 + (u + v) % 3;
      image.res_x[i] = 0.5f;
      image.res_y[i] = -0.25f * u;
      image.res_z[i] = 0.125f * v;
    }
  }
  return image;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  rdpn::write_label_exr(dir / "4x3.exr", labels(4, 3, 1, 3, 0, 2));
  rdpn::write_label_exr(dir / "1x1_empty.exr", labels(1, 1, 0, 0, 0, 0));
  rdpn::write_label_exr(dir / "4x3_compact.exr", labels(4, 3, 1, 3, 0, 2), {},
                        rdpn::LabelFormat::kCompact);
  // Version 3: depth on the background too, kept only inside a region wider than the instance.
  rdpn::LabelImage floor = labels(6, 4, 2, 4, 1, 3);
  std::vector<uint8_t> region(floor.pixel_count(), 0);
  for (size_t i = 0; i < region.size(); ++i) {
    if (floor.depth_mm[i] == 0) floor.depth_mm[i] = 900.0f - static_cast<float>(i);
    region[i] = i % 6 >= 1 && i % 6 < 5;
  }
  rdpn::write_label_exr(dir / "6x4_silhouette_depth.exr", floor, {},
                        rdpn::LabelFormat::kCompactSilhouetteDepth, rdpn::LabelCompression::kFast,
                        region);
  // Version 4: the same frame, its object coordinates predicted with a camera and two poses.
  rdpn::LabelGeometry geometry;
  geometry.camera.fx = geometry.camera.fy = 500.0;
  geometry.camera.cx = 3.0;
  geometry.camera.cy = 2.0;
  geometry.cam_from_obj.resize(4);
  for (size_t i = 0; i < geometry.cam_from_obj.size(); ++i) {
    geometry.cam_from_obj[i].t_mm = {10.0 * static_cast<double>(i), -5.0, 900.0};
  }
  rdpn::write_label_exr(dir / "6x4_predicted.exr", floor, {}, rdpn::LabelFormat::kPredicted,
                        rdpn::LabelCompression::kFast, region, geometry);
  const rdpn::LabelImage wide = labels(24, 20, 5, 19, 3, 17);
  rdpn::LabelExtent extent;
  for (int v = 0; v < wide.height; ++v) {
    const bool inside = v >= 3 && v < 17;
    extent.begin.push_back(inside ? 5 : 0);
    extent.end.push_back(inside ? 19 : 0);
  }
  rdpn::write_label_exr(dir / "24x20_extent.exr", wide, extent);
  return 0;
}
