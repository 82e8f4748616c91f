#include "render/models/model_symmetries.h"

#include <Eigen/Geometry>
#include <cmath>

#include "render/models/json_shape.h"
#include "render/util/error.h"

namespace rdpn {
namespace {

using nlohmann::json;

constexpr double kRigidTolerance = 1e-3;  // BOP files store rotations to ~6 digits

// `count` finite numbers, or an error naming `where`.
std::vector<double> numbers(const json& value, size_t count, const std::string& where,
                            const std::string& what) {
  if (!value.is_array() || value.size() != count)
    throw_input_error(where, "", what, shape_of(value));
  std::vector<double> out;
  for (const json& element : value) {
    if (!element.is_number() || !std::isfinite(element.get<double>())) {
      throw_input_error(where, "", what, value.dump());
    }
    out.push_back(element.get<double>());
  }
  return out;
}

DiscreteSymmetry discrete_symmetry(const json& value, const std::string& where) {
  const char* what = "16 numbers (a row-major 4x4 rigid transform, translation in mm)";
  const std::vector<double> m = numbers(value, 16, where, what);
  Eigen::Matrix3d r;
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) r(row, col) = m[4 * row + col];
  const double orthonormal_error =
      (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double bottom_error =
      std::max({std::abs(m[12]), std::abs(m[13]), std::abs(m[14]), std::abs(m[15] - 1)});
  if (orthonormal_error > kRigidTolerance || bottom_error > kRigidTolerance ||
      r.determinant() <= 0) {
    throw_input_error(where, "", what, value.dump());
  }
  return {Pose{r, Eigen::Vector3d(m[3], m[7], m[11])}};
}

ContinuousSymmetry continuous_symmetry(const json& value, const std::string& where) {
  if (!value.is_object()) {
    throw_input_error(where, "", "an object {\"axis\": [3 numbers], \"offset\": [3 numbers]}",
                      shape_of(value));
  }
  for (const char* key : {"axis", "offset"}) {
    if (!value.contains(key)) throw_input_error(where, key, "3 numbers", "missing");
  }
  const std::vector<double> axis =
      numbers(value["axis"], 3, where + ": axis", "3 numbers (the rotation axis)");
  const std::vector<double> offset =
      numbers(value["offset"], 3, where + ": offset", "3 numbers (a point on the axis, mm)");
  ContinuousSymmetry symmetry;
  symmetry.axis = Eigen::Vector3d(axis[0], axis[1], axis[2]);
  symmetry.offset_mm = Eigen::Vector3d(offset[0], offset[1], offset[2]);
  if (symmetry.axis.norm() == 0) {
    throw_input_error(where + ": axis", "", "a non-zero axis", value["axis"].dump());
  }
  return symmetry;
}

// An integer stays an integer in the file (BOP writes 0 0 0 1), anything else a double.
json number_json(double value) {
  if (std::floor(value) == value && std::abs(value) < 1e15 && !(value == 0 && std::signbit(value)))
    return json(static_cast<int64_t>(value));
  return json(value);
}

}  // namespace

void read_symmetries_json(const json& entry, const std::string& where, ModelSymmetries& out) {
  if (!entry.is_object()) throw_input_error(where, "", "an object", shape_of(entry));
  if (const auto found = entry.find("symmetries_discrete"); found != entry.end()) {
    const std::string key_where = where + ": symmetries_discrete";
    if (!found->is_array()) {
      throw_input_error(key_where, "", "a list of 4x4 transforms (16 numbers, row-major)",
                        shape_of(*found));
    }
    std::vector<DiscreteSymmetry> discrete;
    for (size_t i = 0; i < found->size(); ++i) {
      discrete.push_back(discrete_symmetry((*found)[i], key_where + "[" + std::to_string(i) + "]"));
    }
    out.discrete = std::move(discrete);
  }
  if (const auto found = entry.find("symmetries_continuous"); found != entry.end()) {
    const std::string key_where = where + ": symmetries_continuous";
    if (!found->is_array()) {
      throw_input_error(key_where, "", "a list of {\"axis\": [3 numbers], \"offset\": [3 numbers]}",
                        shape_of(*found));
    }
    std::vector<ContinuousSymmetry> continuous;
    for (size_t i = 0; i < found->size(); ++i) {
      continuous.push_back(
          continuous_symmetry((*found)[i], key_where + "[" + std::to_string(i) + "]"));
    }
    out.continuous = std::move(continuous);
  }
}

void write_symmetries_json(const ModelSymmetries& symmetries, json& entry) {
  if (!symmetries.discrete.empty()) {
    json list = json::array();
    for (const DiscreteSymmetry& s : symmetries.discrete) {
      json matrix = json::array();
      for (int row = 0; row < 4; ++row) {
        for (int col = 0; col < 4; ++col) {
          const double value = row == 3   ? (col == 3 ? 1.0 : 0.0)
                               : col == 3 ? s.transform.t_mm[row]
                                          : s.transform.R(row, col);
          matrix.push_back(number_json(value));
        }
      }
      list.push_back(matrix);
    }
    entry["symmetries_discrete"] = list;
  }
  if (!symmetries.continuous.empty()) {
    json list = json::array();
    for (const ContinuousSymmetry& s : symmetries.continuous) {
      json axis = json::array(), offset = json::array();
      for (int c = 0; c < 3; ++c) {
        axis.push_back(number_json(s.axis[c]));
        offset.push_back(number_json(s.offset_mm[c]));
      }
      list.push_back(json{{"axis", axis}, {"offset", offset}});
    }
    entry["symmetries_continuous"] = list;
  }
}

ModelSymmetries scaled_symmetries(const ModelSymmetries& symmetries, double scale) {
  ModelSymmetries out = symmetries;
  for (DiscreteSymmetry& s : out.discrete) s.transform.t_mm *= scale;
  for (ContinuousSymmetry& s : out.continuous) s.offset_mm *= scale;
  return out;
}

}  // namespace rdpn
