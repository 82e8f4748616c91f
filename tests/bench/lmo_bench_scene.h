#pragma once
// The PBR benchmarks' frame (rdpn_bench_pbr, rdpn_bench_vs_cycles): the first frame of the LM-O
// conformance scene 000002 (real GT poses of the 8 LM-O objects) at 640 x 480, a 3 m x 3 m floor
// quad under the objects (the least-squares plane through their centres, 40 mm farther from the
// camera), materials drawn as a recipe would (objects: their vertex colours with random
// roughness, metallic, specular, tint; the floor: a procedural texture, or a constant colour),
// a 500 x 500 mm area light 900 mm above the objects, a point light and an environment term.
// Camera frame, millimetres.
#include <filesystem>
#include <memory>
#include <vector>

#include "render/appearance/materials.h"
#include "render/appearance/pbr_renderer.h"
#include "render/io/bop_io.h"
#include "render/models/object_db.h"
#include "render/raycast/label_renderer.h"

namespace rdpn::bench {

struct LmoBenchScene {
  /// Loads ../shared/data/lmo-style `lmo` (models/, conformance/test/000002). Throws rdpn::Error
  /// when a file is missing. constant_floor: the floor gets a constant colour instead of a
  /// procedural texture (what another renderer can reproduce exactly).
  LmoBenchScene(const std::filesystem::path& lmo, bool constant_floor);

  std::unique_ptr<ObjectDb> db;
  std::unique_ptr<LabelRenderer> labels;
  std::unique_ptr<PbrRenderer> pbr;
  int im_id = 0;
  Intrinsics camera;
  std::vector<GtInstance> instances;
  std::vector<ExtraInstance> extras;  // the floor: a unit quad (z = 0) scaled to 3000 x 3000 mm
  std::vector<Material> materials;    // instances, then the floor
  Lighting lighting;
};

}  // namespace rdpn::bench
