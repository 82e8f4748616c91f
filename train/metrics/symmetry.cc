#include "train/metrics/symmetry.h"

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "render/util/error.h"

namespace rdpn::metrics {
namespace {

/// The rotations of one continuous symmetry by i * 2 pi / steps about its axis through its
/// offset point, for i = 1 .. steps - 1 (the identity is added once by the caller).
void append_continuous_steps(const ContinuousSymmetry& symmetry, int steps,
                             std::vector<Pose>& out) {
  const Eigen::Vector3d axis = symmetry.axis.normalized();
  const Eigen::Vector3d& offset = symmetry.offset_mm;
  const double step = 2.0 * M_PI / steps;
  for (int i = 1; i < steps; ++i) {
    const Eigen::Matrix3d r = Eigen::AngleAxisd(i * step, axis).toRotationMatrix();
    out.push_back({r, offset - r * offset});  // rotation about the axis through `offset`
  }
}

}  // namespace

std::vector<Pose> symmetry_transforms(const ModelInfo& info, double max_step_rad) {
  RDPN_CHECK(max_step_rad >= 1e-5 && max_step_rad <= M_PI) << "max_step_rad = " << max_step_rad;
  std::vector<Pose> discrete{Pose{}};
  for (const DiscreteSymmetry& s : info.symmetries.discrete) discrete.push_back(s.transform);
  std::vector<Pose> continuous{Pose{}};
  const int steps = static_cast<int>(std::ceil(M_PI / max_step_rad));
  for (const ContinuousSymmetry& s : info.symmetries.continuous) {
    append_continuous_steps(s, steps, continuous);
  }

  std::vector<Pose> all;
  all.reserve(discrete.size() * continuous.size());
  for (const Pose& d : discrete) {
    for (const Pose& c : continuous) all.push_back(c * d);
  }
  return all;
}

bool is_symmetric(const ModelInfo& info) {
  return !info.symmetries.empty();
}

}  // namespace rdpn::metrics
