#pragma once
// Internal to render/appearance: one frame as the PBR integrator renders it (the Embree scene,
// the shaded meshes, the lights and the options). Camera frame, millimetres.
#include <Eigen/Core>
#include <vector>

#include "render/appearance/pbr_renderer.h"
#include "render/appearance/pbr_surface.h"
#include "render/raycast/ray_caster.h"

namespace rdpn::pbr {

/// An AreaLight in float, with its unit normal (edge_u x edge_v) and area (mm^2).
struct AreaGeometry {
  Eigen::Vector3f corner, edge_u, edge_v, normal;  // normal unit
  float area = 0;
  Eigen::Vector3f radiance;
  bool two_sided = false;
};

/// What every block of a frame reads; the pointees outlive the frame's rendering.
struct FrameContext {
  const FrameScene* scene = nullptr;
  const std::vector<SceneItem>* items = nullptr;  // by scene index (instances then extras)
  const Lighting* lighting = nullptr;
  std::vector<AreaGeometry> areas;
  const PbrOptions* options = nullptr;
};

}  // namespace rdpn::pbr
