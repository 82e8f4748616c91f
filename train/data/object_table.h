#pragma once
// Per-object constants the trainer needs, built once from the object database: the normalisation
// of object coordinates and residuals, the K anchors, model points for the point-matching loss
// and the symmetry rotations, as index-aligned tensors (row i = object obj_ids[i]).
#include <torch/torch.h>

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "render/geometry/anchors.h"
#include "render/models/object_db.h"

namespace rdpn::train {

/// How residuals and object coordinates are scaled for the network (a trainer option, DESIGN.md
/// section 3): kExtent divides each axis by the model's tight bbox size on that axis (the
/// official code's choice); kDiameter divides every axis by the diameter.
enum class ResidualNorm { kExtent, kDiameter };
ResidualNorm parse_residual_norm(const std::string& text, const std::string& where);
std::string to_string(ResidualNorm norm);

struct ObjectEntry {
  int obj_id = 0;
  Eigen::Vector3d centre_mm = Eigen::Vector3d::Zero();  // bbox centre, object frame
  Eigen::Vector3d scale_mm = Eigen::Vector3d::Ones();   // per-axis divisor (ResidualNorm)
  AnchorSet anchors;                                    // K anchors, mm, object frame
};

struct ObjectTableOptions {
  int anchors = 32;                // K: must be anchors.json's K when the models folder has one ...
  bool recompute_anchors = false;  // ... unless set: farthest-point anchors with this K (ablations)
  ResidualNorm residual_norm = ResidualNorm::kExtent;
  int pm_points = 3000;       // model points of the rotation loss (fewer if the model has)
  int continuous_steps = 36;  // discretisation of a continuous symmetry
};

struct ObjectTable {
  std::vector<ObjectEntry> entries;
  std::map<int, int> index_of_obj;  // obj_id -> row
  torch::Tensor anchors_norm;       // [n_obj, K, 3] float: (anchor - centre) / scale
  torch::Tensor coord_frame;        // [n_obj, 6] float: centre (mm), then scale (mm)
  torch::Tensor points;             // [n_obj, P, 3] float: model points / largest extent
  torch::Tensor symmetries;         // [n_obj, S, 3, 3] float: rotations, padded with identity
  uint64_t anchors_hash = 0;        // FNV-1a over the anchors (mm floats) of every object
  uint64_t models_hash = 0;         // FNV-1a over vertices and models_info of every object

  int row(int obj_id) const;  // throws rdpn::Error for an object that is not in the table
};

/// Builds the table for `obj_ids` (sorted, unique) of `db`.
ObjectTable make_object_table(const ObjectDb& db, const std::vector<int>& obj_ids,
                              const ObjectTableOptions& options);

/// Every symmetry rotation of a model (BOP models_info semantics: identity, the discrete
/// transforms, each combined with `continuous_steps` rotations about each continuous axis).
/// Translation offsets of the symmetries are dropped: the rotation loss compares rotations only.
std::vector<Eigen::Matrix3d> symmetry_rotations(const ModelInfo& info, int continuous_steps);

}  // namespace rdpn::train
