#pragma once
// Internal to render/appearance: how the PBR integrator fills ray packets. Camera frame, mm.
#include <Eigen/Core>

#include "render/raycast/ray_caster.h"

namespace rdpn::pbr {

/// How far (mm, along the geometric normal) a secondary ray starts off the surface point p.
inline float ray_offset(const Eigen::Vector3f& p) {
  return 5e-5f * p.cwiseAbs().sum() + 0.01f;
}

/// Makes lane `lane` of `rays` the valid ray org + t dir, t in [0, tfar].
inline void set_lane(RayPacket16& rays, int lane, const Eigen::Vector3f& org,
                     const Eigen::Vector3f& dir, float tfar) {
  rays.valid[lane] = -1;
  rays.org_x[lane] = org.x();
  rays.org_y[lane] = org.y();
  rays.org_z[lane] = org.z();
  rays.dir_x[lane] = dir.x();
  rays.dir_y[lane] = dir.y();
  rays.dir_z[lane] = dir.z();
  rays.tnear[lane] = 0.f;
  rays.tfar[lane] = tfar;
}

}  // namespace rdpn::pbr
