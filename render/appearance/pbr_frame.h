#pragma once
// Internal to render/appearance: one frame as the PBR integrator renders it (the Embree scene,
// the shaded meshes, the lights and the options). Camera frame, millimetres.
#include <Eigen/Core>
#include <vector>

#include "render/appearance/pbr_renderer.h"
#include "render/appearance/pbr_surface.h"
#include "render/raycast/ray_caster.h"

namespace rdpn::pbr {

/// An AreaLight in float, with its unit normal (edge_u x edge_v) and area (mm^2). A rectangle
/// (edges at right angles) is sampled uniformly in solid angle; another parallelogram by area.
struct AreaGeometry {
  Eigen::Vector3f corner, edge_u, edge_v, normal;  // normal unit
  float area = 0;
  bool rectangle = false;            // edge_u and edge_v perpendicular
  float length_u = 0, length_v = 0;  // |edge_u|, |edge_v| (mm)
  Eigen::Vector3f unit_u, unit_v;    // edge_u / length_u, edge_v / length_v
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
