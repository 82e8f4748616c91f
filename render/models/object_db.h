#pragma once
// The object database: a BOP models folder (obj_{id:06d}.ply + models_info.json) plus the
// anchors file (anchors.json), read as it is or built from arbitrary CAD files.
#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "render/geometry/anchors.h"
#include "render/geometry/mesh.h"
#include "render/io/bop_io.h"
#include "render/io/label_file.h"
#include "render/models/model_symmetries.h"

namespace rdpn {

/// One entry of BOP's models_info.json. Lengths in mm.
struct ModelInfo {
  double diameter_mm = 0;  // largest distance between two vertices (exact)
  Eigen::Vector3d min_mm = Eigen::Vector3d::Zero();   // min_x, min_y, min_z
  Eigen::Vector3d size_mm = Eigen::Vector3d::Zero();  // size_x, size_y, size_z
  ModelSymmetries symmetries;  // symmetries_discrete, symmetries_continuous (validated)

  Eigen::Vector3d bbox_centre_mm() const { return min_mm + 0.5 * size_mm; }
};

/// Computes diameter (exact: maximum distance over all vertex pairs, in double, with exact
/// pruning; parallel), min and size of the vertex bounding box. Symmetries are left empty.
ModelInfo compute_model_info(const TriangleMesh& mesh);

/// The model's anchors as the project defines them: farthest_point_anchors over the vertices,
/// started from the vertex farthest from the vertex bbox centre (compute_model_info's). Throws
/// rdpn::Error (without the file name) for a bad k.
AnchorSet compute_anchors(const TriangleMesh& mesh, int k);

struct ObjectModel {
  int obj_id = 0;
  TriangleMesh mesh;
  ModelInfo info;
  AnchorSet anchors;
};

class ObjectDb {
 public:
  /// Reads a BOP models folder: every obj_{id:06d}.ply listed in models_info.json, and
  /// anchors.json if present. Without anchors.json (a plain BOP folder such as LM-O's) anchors
  /// are computed with farthest_point_anchors and `default_k`. Throws rdpn::Error naming the file
  /// and field for anything missing or malformed.
  static ObjectDb load(const std::filesystem::path& models_dir, int default_k = 32);

  const std::map<int, ObjectModel>& objects() const { return objects_; }
  const ObjectModel& at(int obj_id) const;  // throws rdpn::Error for an unknown id
  bool contains(int obj_id) const { return objects_.count(obj_id) != 0; }
  std::vector<int> ids() const;

  void add(ObjectModel model);  // replaces an existing id

  /// The anchors.json the anchors were read from; empty when they were computed (no such file).
  const std::filesystem::path& anchors_file() const { return anchors_file_; }

  /// Writes obj_{id:06d}.ply, models_info.json and anchors.json into `models_dir` (created),
  /// every file atomically, models_info.json last (a folder without it is not complete). A texture
  /// outside `models_dir` (or embedded in the source file) is written beside the model as
  /// obj_{id:06d}.<ext> and the PLY names it.
  void save(const std::filesystem::path& models_dir) const;

 private:
  std::map<int, ObjectModel> objects_;
  std::filesystem::path anchors_file_;
};

/// K has one source of truth, the models folder's anchors.json: when the anchors were read from
/// it, a setting that asks for another K (`setting` names it, e.g. "recipe.yaml: anchors") is an
/// rdpn::Error naming both, never a silent recomputation. Without anchors.json (computed anchors)
/// there is nothing to disagree with.
void require_anchor_count(const ObjectDb& db, int k, const std::string& setting);

/// The anchors of the object each instance of an image shows (instance = index in `gt` + 1), for
/// read_label_exr; null for an instance out of range or an obj_id `db` lacks. Holds references to
/// `db` and `gt`: use it while they live.
InstanceAnchors instance_anchors(const ObjectDb& db, const std::vector<GtInstance>& gt);

/// One entry of models_info.json <-> ModelInfo (the file keys entries by obj_id: "1": {...}).
/// Keys: diameter, min_x, min_y, min_z, size_x, size_y, size_z, and symmetries_discrete /
/// symmetries_continuous when non-empty. `where` names the entry in error messages
/// (e.g. "models/models_info.json: \"10\"").
nlohmann::json model_info_to_json(const ModelInfo& info);
ModelInfo model_info_from_json(const nlohmann::json& entry, const std::string& where);

/// The file name of a model in a BOP models folder: obj_{id:06d}.ply.
std::string model_file_name(int obj_id);

/// anchors.json: {"<obj_id>": [[x, y, z], ...], ...}, millimetres, object frame.
std::map<int, std::vector<Eigen::Vector3f>> read_anchors_json(const std::filesystem::path& file);
void write_anchors_json(const std::filesystem::path& file,
                        const std::map<int, std::vector<Eigen::Vector3f>>& anchors);

}  // namespace rdpn
