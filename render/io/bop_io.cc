#include "render/io/bop_io.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <system_error>

#include "render/util/error.h"
#include "render/util/json_io.h"

namespace rdpn {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Largest |(R^T R - I)_ij| accepted for cam_R_m2c / cam_R_w2c. 1e-3 is too tight for real BOP
// files: LM-O's own ground truth (test scene 2, obj 8) reaches 1.95e-3 (det 1.0029). 1e-2 keeps
// all of it and still rejects a matrix scaled by 1 %, a reflection or a garbled row.
constexpr double kRotationTolerance = 1e-2;

std::string im_where(const fs::path& file, int im_id) {
  return file.string() + ": im_id " + std::to_string(im_id);
}

std::string instance_where(const fs::path& file, int im_id, size_t index) {
  return im_where(file, im_id) + ", instance " + std::to_string(index);
}

/// The top-level object of a BOP per-image file; throws naming the file otherwise.
json read_top_level_object(const fs::path& file) {
  json root = read_json(file);
  if (!root.is_object()) {
    throw_input_error(file.string(), "", "a JSON object keyed by im_id", root.type_name());
  }
  return root;
}

const json& require_array(const json& value, const std::string& where, const std::string& what) {
  if (!value.is_array()) throw_input_error(where, "", what, value.type_name());
  return value;
}

void require_object(const json& value, const std::string& where, const std::string& what) {
  if (!value.is_object()) throw_input_error(where, "", what, value.type_name());
}

std::string format_number(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

/// A row-major 3x3 rotation; throws naming `where` if it is not orthonormal within
/// kRotationTolerance or has a non-positive determinant.
Eigen::Matrix3d read_rotation(const json& value, const std::string& where) {
  double r[9];
  read_number_array(value, 9, r, where);
  Eigen::Matrix3d R;
  R << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  const double deviation = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double det = R.determinant();
  if (!(deviation <= kRotationTolerance) || !(det > 0)) {
    throw_input_error(
        where, "",
        "a rotation matrix (orthonormal within " + format_number(kRotationTolerance) + ", det > 0)",
        "max |R^T R - I| = " + format_number(deviation) + ", det = " + format_number(det));
  }
  return R;
}

Eigen::Vector3d read_vector3(const json& value, const std::string& where) {
  double t[3];
  read_number_array(value, 3, t, where);
  return {t[0], t[1], t[2]};
}

std::array<int, 4> read_box(const json& value, const std::string& where) {
  if (!value.is_array() || value.size() != 4) {
    throw_input_error(where, "", "an array of 4 integers (x, y, w, h)",
                      value.is_array() ? std::to_string(value.size()) + " elements"
                                       : std::string(value.type_name()));
  }
  std::array<int, 4> box{};
  for (int i = 0; i < 4; ++i) box[i] = read_int(value[i], where + "[" + std::to_string(i) + "]");
  const bool empty = box == std::array<int, 4>{-1, -1, -1, -1};
  if (!empty && (box[2] < 0 || box[3] < 0)) {
    throw_input_error(where, "", "w >= 0 and h >= 0, or [-1, -1, -1, -1]",
                      "[" + std::to_string(box[0]) + ", " + std::to_string(box[1]) + ", " +
                          std::to_string(box[2]) + ", " + std::to_string(box[3]) + "]");
  }
  return box;
}

int read_count(const json& object, const std::string& key, const std::string& where) {
  const int count = read_int(require(object, key, where, "an integer"), where + ": " + key);
  if (count < 0) throw_input_error(where, key, "a count >= 0", std::to_string(count));
  return count;
}

double read_positive(const json& object, const std::string& key, const std::string& where) {
  const double value = read_number(require(object, key, where, "a number"), where + ": " + key);
  if (!(value > 0) || !std::isfinite(value)) {
    throw_input_error(where, key, "a positive number", format_number(value));
  }
  return value;
}

json matrix_to_json(const Eigen::Matrix3d& R) {
  json out = json::array();
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) out.push_back(R(row, col));
  }
  return out;
}

json vector_to_json(const Eigen::Vector3d& t) {
  return json::array({t.x(), t.y(), t.z()});
}

json box_to_json(const std::array<int, 4>& box) {
  return json::array({box[0], box[1], box[2], box[3]});
}

}  // namespace

// --- camera.json ---------------------------------------------------------------------------

ImageCamera read_camera_json(const fs::path& file) {
  const json root = read_json(file);
  const std::string where = file.string();
  require_object(root, where, "a JSON object with cx, cy, fx, fy, width, height, depth_scale");
  ImageCamera camera;
  Intrinsics& k = camera.intrinsics;
  auto number = [&](const char* key) {
    const double value = read_number(require(root, key, where, "a number"), where + ": " + key);
    if (!std::isfinite(value)) throw_input_error(where, key, "a finite number", "not finite");
    return value;
  };
  k.fx = read_positive(root, "fx", where);
  k.fy = read_positive(root, "fy", where);
  k.cx = number("cx");
  k.cy = number("cy");
  k.width = read_int(require(root, "width", where, "an integer"), where + ": width");
  k.height = read_int(require(root, "height", where, "an integer"), where + ": height");
  if (k.width <= 0)
    throw_input_error(where, "width", "a positive integer", std::to_string(k.width));
  if (k.height <= 0) {
    throw_input_error(where, "height", "a positive integer", std::to_string(k.height));
  }
  camera.depth_scale = read_positive(root, "depth_scale", where);
  return camera;
}

void write_camera_json(const fs::path& file, const ImageCamera& camera) {
  const Intrinsics& k = camera.intrinsics;
  json root = json::object();
  root["cx"] = k.cx;
  root["cy"] = k.cy;
  root["depth_scale"] = camera.depth_scale;
  root["fx"] = k.fx;
  root["fy"] = k.fy;
  root["height"] = k.height;
  root["width"] = k.width;
  write_json(file, root);
}

// --- scene_gt.json -------------------------------------------------------------------------

SceneGt read_scene_gt(const fs::path& file) {
  const json root = read_top_level_object(file);
  SceneGt gt;
  for (const auto& item : root.items()) {
    const int im_id = parse_int_key(item.key(), file.string());
    const std::string where_im = im_where(file, im_id);
    const json& instances = require_array(item.value(), where_im, "an array of instances");
    std::vector<GtInstance>& out = gt[im_id];
    out.reserve(instances.size());
    for (size_t i = 0; i < instances.size(); ++i) {
      const std::string where = instance_where(file, im_id, i);
      const json& instance = instances[i];
      require_object(instance, where, "an object with cam_R_m2c, cam_t_m2c, obj_id");
      GtInstance g;
      g.cam_from_obj.R = read_rotation(
          require(instance, "cam_R_m2c", where, "an array of 9 numbers"), where + ": cam_R_m2c");
      g.cam_from_obj.t_mm = read_vector3(
          require(instance, "cam_t_m2c", where, "an array of 3 numbers"), where + ": cam_t_m2c");
      g.obj_id = read_int(require(instance, "obj_id", where, "an integer"), where + ": obj_id");
      if (g.obj_id <= 0) {
        throw_input_error(where, "obj_id", "a positive integer", std::to_string(g.obj_id));
      }
      out.push_back(g);
    }
  }
  return gt;
}

void write_scene_gt(const fs::path& file, const SceneGt& gt) {
  json root = json::object();
  for (const auto& [im_id, instances] : gt) {
    json list = json::array();
    for (const GtInstance& g : instances) {
      json instance = json::object();
      instance["cam_R_m2c"] = matrix_to_json(g.cam_from_obj.R);
      instance["cam_t_m2c"] = vector_to_json(g.cam_from_obj.t_mm);
      instance["obj_id"] = g.obj_id;
      list.push_back(std::move(instance));
    }
    root[std::to_string(im_id)] = std::move(list);
  }
  write_json(file, root);
}

// --- scene_camera.json ---------------------------------------------------------------------

SceneCamera read_scene_camera(const fs::path& file, int width, int height) {
  const json root = read_top_level_object(file);
  SceneCamera cameras;
  for (const auto& item : root.items()) {
    const int im_id = parse_int_key(item.key(), file.string());
    const std::string where = im_where(file, im_id);
    const json& entry = item.value();
    require_object(entry, where, "an object with cam_K and depth_scale");
    ImageCamera camera;
    double cam_K[9];
    read_number_array(require(entry, "cam_K", where, "an array of 9 numbers"), 9, cam_K,
                      where + ": cam_K");
    camera.intrinsics = Intrinsics::from_cam_K(cam_K, width, height, where);
    camera.depth_scale = read_positive(entry, "depth_scale", where);
    const bool has_R = entry.contains("cam_R_w2c");
    const bool has_t = entry.contains("cam_t_w2c");
    if (has_R != has_t) {
      throw_input_error(where, has_R ? "cam_t_w2c" : "cam_R_w2c",
                        "both cam_R_w2c and cam_t_w2c, or neither", "missing");
    }
    if (has_R) {
      camera.has_cam_from_world = true;
      camera.cam_from_world.R = read_rotation(entry["cam_R_w2c"], where + ": cam_R_w2c");
      camera.cam_from_world.t_mm = read_vector3(entry["cam_t_w2c"], where + ": cam_t_w2c");
    }
    cameras[im_id] = camera;
  }
  return cameras;
}

void write_scene_camera(const fs::path& file, const SceneCamera& cameras) {
  json root = json::object();
  for (const auto& [im_id, camera] : cameras) {
    const Intrinsics& k = camera.intrinsics;
    json entry = json::object();
    entry["cam_K"] = json::array({k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0});
    if (camera.has_cam_from_world) {
      entry["cam_R_w2c"] = matrix_to_json(camera.cam_from_world.R);
      entry["cam_t_w2c"] = vector_to_json(camera.cam_from_world.t_mm);
    }
    entry["depth_scale"] = camera.depth_scale;
    root[std::to_string(im_id)] = std::move(entry);
  }
  write_json(file, root);
}

// --- scene_gt_info.json --------------------------------------------------------------------

SceneGtInfo read_scene_gt_info(const fs::path& file) {
  const json root = read_top_level_object(file);
  SceneGtInfo info;
  for (const auto& item : root.items()) {
    const int im_id = parse_int_key(item.key(), file.string());
    const std::string where_im = im_where(file, im_id);
    const json& instances = require_array(item.value(), where_im, "an array of instances");
    std::vector<GtInfo>& out = info[im_id];
    out.reserve(instances.size());
    for (size_t i = 0; i < instances.size(); ++i) {
      const std::string where = instance_where(file, im_id, i);
      const json& instance = instances[i];
      require_object(instance, where,
                     "an object with bbox_obj, bbox_visib, px_count_all, px_count_valid, "
                     "px_count_visib, visib_fract");
      GtInfo g;
      g.bbox_obj = read_box(require(instance, "bbox_obj", where, "an array of 4 integers"),
                            where + ": bbox_obj");
      g.bbox_visib = read_box(require(instance, "bbox_visib", where, "an array of 4 integers"),
                              where + ": bbox_visib");
      g.px_count_all = read_count(instance, "px_count_all", where);
      g.px_count_valid = read_count(instance, "px_count_valid", where);
      g.px_count_visib = read_count(instance, "px_count_visib", where);
      g.visib_fract =
          read_number(require(instance, "visib_fract", where, "a number"), where + ": visib_fract");
      if (!(g.visib_fract >= 0 && g.visib_fract <= 1)) {
        throw_input_error(where, "visib_fract", "a number in [0, 1]", format_number(g.visib_fract));
      }
      out.push_back(g);
    }
  }
  return info;
}

void write_scene_gt_info(const fs::path& file, const SceneGtInfo& info) {
  json root = json::object();
  for (const auto& [im_id, instances] : info) {
    json list = json::array();
    for (const GtInfo& g : instances) {
      json instance = json::object();
      instance["bbox_obj"] = box_to_json(g.bbox_obj);
      instance["bbox_visib"] = box_to_json(g.bbox_visib);
      instance["px_count_all"] = g.px_count_all;
      instance["px_count_valid"] = g.px_count_valid;
      instance["px_count_visib"] = g.px_count_visib;
      instance["visib_fract"] = g.visib_fract;
      list.push_back(std::move(instance));
    }
    root[std::to_string(im_id)] = std::move(list);
  }
  write_json(file, root);
}

// --- paths ---------------------------------------------------------------------------------

std::string zero_padded6(int value) {
  RDPN_CHECK(value >= 0) << "value = " << value;
  char buffer[16];
  std::snprintf(buffer, sizeof(buffer), "%06d", value);
  return buffer;
}

fs::path ScenePaths::rgb(int im_id, const char* ext) const {
  return dir / "rgb" / (zero_padded6(im_id) + ext);
}

fs::path ScenePaths::depth(int im_id) const {
  return dir / "depth" / (zero_padded6(im_id) + ".png");
}

fs::path ScenePaths::mask(int im_id, int gt_id) const {
  return dir / "mask" / (zero_padded6(im_id) + "_" + zero_padded6(gt_id) + ".png");
}

fs::path ScenePaths::mask_visib(int im_id, int gt_id) const {
  return dir / "mask_visib" / (zero_padded6(im_id) + "_" + zero_padded6(gt_id) + ".png");
}

fs::path ScenePaths::labels(int im_id) const {
  return dir / "labels" / (zero_padded6(im_id) + ".exr");
}

std::vector<int> list_scene_ids(const fs::path& split_dir) {
  std::error_code error;
  if (!fs::is_directory(split_dir, error)) {
    throw_input_error(split_dir.string(), "", "a BOP split folder",
                      fs::exists(split_dir, error) ? "not a folder" : "no such folder");
  }
  std::vector<int> ids;
  fs::directory_iterator it(split_dir, error);
  if (error) throw_input_error(split_dir.string(), "", "a readable folder", error.message());
  for (const fs::directory_entry& entry : it) {
    const std::string name = entry.path().filename().string();
    if (name.size() != 6 ||
        !std::all_of(name.begin(), name.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      continue;
    }
    if (!entry.is_directory(error)) continue;
    ids.push_back(std::stoi(name));
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

}  // namespace rdpn
