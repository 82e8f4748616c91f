#include "train/metrics/symmetry.h"

#include <cmath>
#include <string>

#include "render/util/error.h"

namespace rdpn::metrics {
namespace {

using nlohmann::json;

constexpr const char* kWhere = "model info";
constexpr double kRigidTolerance = 1e-3;  // BOP files store rotations to ~6 digits

bool is_number_list(const json& value, size_t count) {
  if (!value.is_array() || value.size() != count) return false;
  for (const json& element : value) {
    if (!element.is_number() || !std::isfinite(element.get<double>())) return false;
  }
  return true;
}

Eigen::Vector3d vector3(const json& value) {
  return {value[0].get<double>(), value[1].get<double>(), value[2].get<double>()};
}

bool is_rigid(const Eigen::Matrix4d& m) {
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double orthonormal_error =
      (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double bottom_error = (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff();
  return orthonormal_error <= kRigidTolerance && bottom_error <= kRigidTolerance &&
         r.determinant() > 0;
}

/// One symmetries_discrete entry (row-major 4x4, translation in mm), kept verbatim.
Pose discrete_symmetry(const json& entry, size_t index) {
  const std::string field = "symmetries_discrete[" + std::to_string(index) + "]";
  const char* expected = "a row-major 4x4 rigid transform (16 numbers, translation in mm)";
  if (!is_number_list(entry, 16)) throw_input_error(kWhere, field, expected, entry.dump());
  Eigen::Matrix4d m;
  for (int row = 0; row < 4; ++row) {
    for (int col = 0; col < 4; ++col) m(row, col) = entry[4 * row + col].get<double>();
  }
  if (!is_rigid(m)) throw_input_error(kWhere, field, expected, entry.dump());
  return {m.topLeftCorner<3, 3>(), m.topRightCorner<3, 1>()};
}

/// The rotations of one symmetries_continuous entry by i * 2 pi / steps about its axis through
/// its offset point, for i = 1 .. steps - 1 (the identity is added once by the caller).
void append_continuous_steps(const json& entry, size_t index, int steps, std::vector<Pose>& out) {
  const std::string field = "symmetries_continuous[" + std::to_string(index) + "]";
  const char* expected = "{\"axis\": [3 numbers, non-zero], \"offset\": [3 numbers, mm]}";
  if (!entry.is_object() || !entry.contains("axis") || !entry.contains("offset") ||
      !is_number_list(entry["axis"], 3) || !is_number_list(entry["offset"], 3)) {
    throw_input_error(kWhere, field, expected, entry.dump());
  }
  const Eigen::Vector3d axis = vector3(entry["axis"]);
  if (axis.norm() == 0) throw_input_error(kWhere, field, expected, entry.dump());
  const Eigen::Vector3d offset = vector3(entry["offset"]);
  const double step = 2.0 * M_PI / steps;
  for (int i = 1; i < steps; ++i) {
    const Eigen::Matrix3d r = Eigen::AngleAxisd(i * step, axis.normalized()).toRotationMatrix();
    out.push_back({r, offset - r * offset});  // rotation about the axis through `offset`
  }
}

const json& list_or_empty(const json& value) {
  static const json empty = json::array();
  return value.is_null() ? empty : value;
}

}  // namespace

std::vector<Pose> symmetry_transforms(const ModelInfo& info, double max_step_rad) {
  RDPN_CHECK(max_step_rad >= 1e-5 && max_step_rad <= M_PI) << "max_step_rad = " << max_step_rad;
  const json& discrete_json = list_or_empty(info.symmetries_discrete);
  const json& continuous_json = list_or_empty(info.symmetries_continuous);
  if (!discrete_json.is_array()) {
    throw_input_error(kWhere, "symmetries_discrete", "a list", discrete_json.dump());
  }
  if (!continuous_json.is_array()) {
    throw_input_error(kWhere, "symmetries_continuous", "a list", continuous_json.dump());
  }

  std::vector<Pose> discrete{Pose{}};
  for (size_t i = 0; i < discrete_json.size(); ++i) {
    discrete.push_back(discrete_symmetry(discrete_json[i], i));
  }
  std::vector<Pose> continuous{Pose{}};
  const int steps = static_cast<int>(std::ceil(M_PI / max_step_rad));
  for (size_t i = 0; i < continuous_json.size(); ++i) {
    append_continuous_steps(continuous_json[i], i, steps, continuous);
  }

  std::vector<Pose> all;
  all.reserve(discrete.size() * continuous.size());
  for (const Pose& d : discrete) {
    for (const Pose& c : continuous) all.push_back(c * d);
  }
  return all;
}

bool is_symmetric(const ModelInfo& info) {
  return !list_or_empty(info.symmetries_discrete).empty() ||
         !list_or_empty(info.symmetries_continuous).empty();
}

}  // namespace rdpn::metrics
