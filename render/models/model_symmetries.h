#pragma once
// The symmetries of a model (BOP models_info.json: symmetries_discrete, symmetries_continuous),
// parsed and validated once, when the file is read; everything downstream (the metrics, the
// rotation loss's symmetry set, the model builder) works on these typed values.
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "render/geometry/pose.h"

namespace rdpn {

/// x -> R x + t_mm in the model frame (BOP: a row-major 4x4 whose last row is 0 0 0 1). R is a
/// rotation to BOP's printed precision (orthonormal within 1e-3, determinant > 0).
struct DiscreteSymmetry {
  Pose transform;
};

/// Every rotation about the line through offset_mm along axis (model frame).
struct ContinuousSymmetry {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // non-zero, as the file gives it
  Eigen::Vector3d offset_mm = Eigen::Vector3d::Zero();
};

struct ModelSymmetries {
  std::vector<DiscreteSymmetry> discrete;
  std::vector<ContinuousSymmetry> continuous;

  bool empty() const { return discrete.empty() && continuous.empty(); }
};

/// Reads the symmetries_* keys of a models_info.json entry into `out`; a key the entry gives
/// replaces that list, a key it lacks leaves it. Throws rdpn::Error naming `where`, the key and
/// element for a malformed list, a matrix that is not 16 numbers of a rigid transform, or an axis
/// that is not 3 non-zero numbers.
void read_symmetries_json(const nlohmann::json& entry, const std::string& where,
                          ModelSymmetries& out);

/// Writes the non-empty lists into `entry` as BOP does (numbers that are integers are written
/// as integers, so a file read and written again keeps its bytes).
void write_symmetries_json(const ModelSymmetries& symmetries, nlohmann::json& entry);

/// The symmetries of the same model in other units: translations and offsets times `scale`.
ModelSymmetries scaled_symmetries(const ModelSymmetries& symmetries, double scale);

}  // namespace rdpn
