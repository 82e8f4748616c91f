#include "train/data/object_table.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cstring>

#include "render/util/error.h"

namespace rdpn::train {
namespace {

void fnv_bytes(uint64_t& hash, const void* data, size_t size) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) {
    hash ^= bytes[i];
    hash *= 1099511628211ull;
  }
}

}  // namespace

ResidualNorm parse_residual_norm(const std::string& text, const std::string& where) {
  if (text == "extent") return ResidualNorm::kExtent;
  if (text == "diameter") return ResidualNorm::kDiameter;
  throw_input_error("", where, "extent or diameter", text);
}

std::string to_string(ResidualNorm norm) {
  return norm == ResidualNorm::kExtent ? "extent" : "diameter";
}

int ObjectTable::row(int obj_id) const {
  const auto it = index_of_obj.find(obj_id);
  if (it == index_of_obj.end())
    throw_input_error("", "obj_id", "an object of the training set", std::to_string(obj_id));
  return it->second;
}

std::vector<Eigen::Matrix3d> symmetry_rotations(const ModelInfo& info, int continuous_steps) {
  std::vector<Eigen::Matrix3d> discrete{Eigen::Matrix3d::Identity()};
  for (const DiscreteSymmetry& s : info.symmetries.discrete) discrete.push_back(s.transform.R);
  if (info.symmetries.continuous.empty()) return discrete;
  std::vector<Eigen::Matrix3d> all;
  for (const ContinuousSymmetry& s : info.symmetries.continuous) {
    const Eigen::Vector3d axis = s.axis.normalized();
    for (const Eigen::Matrix3d& d : discrete) {
      for (int i = 0; i < continuous_steps; ++i) {
        const double angle = 2.0 * M_PI * i / continuous_steps;
        all.push_back(Eigen::AngleAxisd(angle, axis).toRotationMatrix() * d);
      }
    }
  }
  return all;
}

ObjectTable make_object_table(const ObjectDb& db, const std::vector<int>& obj_ids,
                              const ObjectTableOptions& options) {
  RDPN_CHECK(!obj_ids.empty());
  ObjectTable table;
  table.anchors_hash = table.models_hash = 1469598103934665603ull;
  const int n = static_cast<int>(obj_ids.size()), k = options.anchors;
  std::vector<std::vector<Eigen::Matrix3d>> symmetries;
  size_t max_symmetries = 1;
  table.anchors_norm = torch::zeros({n, std::max(k, 1), 3});
  table.points = torch::zeros({n, options.pm_points, 3});
  table.coord_frame = torch::zeros({n, 6});
  for (int row = 0; row < n; ++row) {
    const ObjectModel& model = db.at(obj_ids[row]);
    ObjectEntry entry;
    entry.obj_id = model.obj_id;
    entry.centre_mm = model.info.bbox_centre_mm();
    if (options.residual_norm == ResidualNorm::kExtent) {
      entry.scale_mm = model.info.size_mm.cwiseMax(1e-3);
    } else {
      entry.scale_mm = Eigen::Vector3d::Constant(std::max(model.info.diameter_mm, 1e-3));
    }
    if (!options.recompute_anchors && static_cast<int>(model.anchors.size()) != k) {
      require_anchor_count(db, k, "model.anchors (or model.recompute_anchors: true)");
    }
    entry.anchors = static_cast<int>(model.anchors.size()) == k && !options.recompute_anchors
                        ? model.anchors
                        : AnchorSet(compute_anchors(model.mesh, k));
    auto frame = table.coord_frame.accessor<float, 2>();
    for (int c = 0; c < 3; ++c) {
      frame[row][c] = static_cast<float>(entry.centre_mm[c]);
      frame[row][3 + c] = static_cast<float>(entry.scale_mm[c]);
    }
    auto anchors = table.anchors_norm.accessor<float, 3>();
    for (int i = 0; i < k; ++i) {
      const Eigen::Vector3d a =
          (entry.anchors[i].cast<double>() - entry.centre_mm).cwiseQuotient(entry.scale_mm);
      for (int c = 0; c < 3; ++c) anchors[row][i][c] = static_cast<float>(a[c]);
    }
    fnv_bytes(table.anchors_hash, entry.anchors.anchors_mm().data(),
              entry.anchors.anchors_mm().size() * sizeof(Eigen::Vector3f));
    const auto& vertices = model.mesh.vertices_mm;
    fnv_bytes(table.models_hash, vertices.data(), vertices.size() * sizeof(Eigen::Vector3f));
    const std::string info = model_info_to_json(model.info).dump();
    fnv_bytes(table.models_hash, info.data(), info.size());
    // Evenly strided (deterministic) subset of the vertices, divided by the largest extent.
    const double extent = std::max(model.info.size_mm.maxCoeff(), 1e-3);
    auto points = table.points.accessor<float, 3>();
    RDPN_CHECK(!vertices.empty());
    for (int i = 0; i < options.pm_points; ++i) {
      const size_t index = static_cast<size_t>(i) * vertices.size() / options.pm_points;
      for (int c = 0; c < 3; ++c)
        points[row][i][c] = static_cast<float>(vertices[index][c] / extent);
    }
    symmetries.push_back(symmetry_rotations(model.info, options.continuous_steps));
    max_symmetries = std::max(max_symmetries, symmetries.back().size());
    table.index_of_obj[entry.obj_id] = row;
    table.entries.push_back(std::move(entry));
  }
  table.symmetries = torch::eye(3).repeat({n, static_cast<int64_t>(max_symmetries), 1, 1});
  auto s = table.symmetries.accessor<float, 4>();
  for (int row = 0; row < n; ++row)
    for (size_t j = 0; j < symmetries[row].size(); ++j)
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) s[row][j][a][b] = static_cast<float>(symmetries[row][j](a, b));
  return table;
}

}  // namespace rdpn::train
