#pragma once
// The BOP dataset format (bop_toolkit's docs/bop_datasets_format.md), as read and written here.
//
//   DATASET/camera.json                       camera of the dataset (fx, fy, cx, cy, width,
//                                             height, depth_scale)
//   DATASET/models/                           object database (object_db.h)
//   DATASET/SPLIT/{scene_id:06d}/scene_gt.json, scene_camera.json, scene_gt_info.json
//   DATASET/SPLIT/{scene_id:06d}/rgb/{im_id:06d}.png|jpg, depth/{im_id:06d}.png (uint16)
//   DATASET/SPLIT/{scene_id:06d}/mask/{im_id:06d}_{gt_id:06d}.png, mask_visib/...
//   DATASET/SPLIT/{scene_id:06d}/labels/{im_id:06d}.exr  (label_file.h)
#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "render/geometry/camera.h"
#include "render/geometry/pose.h"

namespace rdpn {

/// One ground-truth instance of scene_gt.json.
struct GtInstance {
  int obj_id = 0;
  Pose cam_from_obj;  // cam_R_m2c, cam_t_m2c (mm)
};

/// One image of scene_camera.json.
struct ImageCamera {
  Intrinsics intrinsics;     // width and height from camera.json or the image itself
  double depth_scale = 0.1;  // depth_mm = png value * depth_scale
  // Optional world-to-camera pose (cam_R_w2c, cam_t_w2c); identity when absent.
  bool has_cam_from_world = false;
  Pose cam_from_world;
};

/// One instance of scene_gt_info.json, exactly bop_toolkit's fields.
/// Boxes are (x, y, w, h) with w = max - min, h = max - min; (-1, -1, -1, -1) when empty.
struct GtInfo {
  std::array<int, 4> bbox_obj{-1, -1, -1, -1};
  std::array<int, 4> bbox_visib{-1, -1, -1, -1};
  int px_count_all = 0;
  int px_count_valid = 0;
  int px_count_visib = 0;
  double visib_fract = 0;
};

/// Keyed by im_id, as in the files.
using SceneGt = std::map<int, std::vector<GtInstance>>;
using SceneCamera = std::map<int, ImageCamera>;
using SceneGtInfo = std::map<int, std::vector<GtInfo>>;

/// The dataset-level camera.json. Throws rdpn::Error naming file and field.
ImageCamera read_camera_json(const std::filesystem::path& file);
void write_camera_json(const std::filesystem::path& file, const ImageCamera& camera);

/// Readers validate every field and throw rdpn::Error naming file, im_id, instance index and field.
/// Rotations (cam_R_m2c, cam_R_w2c) must have max |R^T R - I| <= 1e-2 (LM-O's own ground truth
/// reaches 2e-3) and det > 0; they are kept exactly as read, not re-orthonormalised.
SceneGt read_scene_gt(const std::filesystem::path& file);
void write_scene_gt(const std::filesystem::path& file, const SceneGt& gt);

/// `image_size` gives width and height (scene_camera.json does not store them).
SceneCamera read_scene_camera(const std::filesystem::path& file, int width, int height);
void write_scene_camera(const std::filesystem::path& file, const SceneCamera& cameras);

SceneGtInfo read_scene_gt_info(const std::filesystem::path& file);
void write_scene_gt_info(const std::filesystem::path& file, const SceneGtInfo& info);

/// Paths inside a scene folder.
struct ScenePaths {
  std::filesystem::path dir;  // DATASET/SPLIT/{scene_id:06d}
  std::filesystem::path scene_gt() const { return dir / "scene_gt.json"; }
  std::filesystem::path scene_camera() const { return dir / "scene_camera.json"; }
  std::filesystem::path scene_gt_info() const { return dir / "scene_gt_info.json"; }
  std::filesystem::path rgb(int im_id, const char* ext = ".png") const;
  std::filesystem::path depth(int im_id) const;
  std::filesystem::path mask(int im_id, int gt_id) const;
  std::filesystem::path mask_visib(int im_id, int gt_id) const;
  std::filesystem::path labels(int im_id) const;
};

/// "{value:06d}".
std::string zero_padded6(int value);

/// Scene ids present in DATASET/SPLIT (folders named by six digits), sorted.
std::vector<int> list_scene_ids(const std::filesystem::path& split_dir);

}  // namespace rdpn
