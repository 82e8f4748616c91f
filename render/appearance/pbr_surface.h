#pragma once
// Internal to render/appearance: what the PBR integrator shades. A SceneItem is one placed mesh
// of the frame with its material; a Surface is the point a ray hit, with its normals and the
// material's BRDF parameters there. Camera frame, millimetres; normals and directions unit.
#include <Eigen/Core>
#include <vector>

#include "render/appearance/materials.h"
#include "render/geometry/mesh.h"
#include "render/raycast/ray_caster.h"

namespace rdpn::pbr {

/// One mesh of the frame (a scene index: instances then extras) as the integrator shades it.
struct SceneItem {
  const TriangleMesh* mesh = nullptr;
  Eigen::Matrix3f normal_to_cam;  // R * diag(1 / scale): object normals to the camera frame
  Eigen::Vector3f scale;
  Material material;
  const std::vector<Eigen::Vector3f>* linear_colors = nullptr;  // kMesh, no texture
  const TextureImage* texture = nullptr;                        // kMesh with UVs
};

struct Surface {
  Eigen::Vector3f p;   // camera frame, mm
  Eigen::Vector3f ng;  // geometric normal, unit, facing wo
  Eigen::Vector3f ns;  // shading normal, unit, same side as ng
  Eigen::Vector3f wo;  // towards the viewer, unit
  Eigen::Vector3f diffuse;
  Eigen::Vector3f f0;
  float f90 = 1;
  float alpha = 0.25f;
  float roughness = 0.5f;
  Eigen::Vector3f emission;
};

// The surface seen by a hit of the ray org + t dir. `secondary` (bounce hits, whose colour is
// blurred by the diffuse bounce anyway) uses a procedural texture's mean colour, not the pattern.
Surface surface_at(const SceneItem& item, const RayHit& hit, const Eigen::Vector3f& org,
                   const Eigen::Vector3f& dir, bool secondary);

}  // namespace rdpn::pbr
