#include "render/scene/recipe_reader.h"

#include <algorithm>
#include <cmath>

#include "render/scene/camera_presets.h"
#include "render/util/atomic_file.h"
#include "render/util/error.h"
#include "render/util/folder_name.h"
#include "render/util/yaml_reader.h"

namespace rdpn {
namespace fs = std::filesystem;

namespace {

using yaml::as_integer;
using yaml::as_number;
using yaml::as_string;
using yaml::check_map;
using yaml::fail;
using yaml::join;
using yaml::read_bool;
using yaml::read_choice;
using yaml::read_float;
using yaml::read_float_range;
using yaml::read_int;
using yaml::read_int_range;
using yaml::read_number;
using yaml::read_range;
using yaml::resolve_path;
using yaml::where;
using Ctx = yaml::Context;

// Images up to 16384 px a side: a frame's label buffers are then at most about 10 GB, not
// the minutes-long allocation of a typo like 100000 x 100000.
constexpr int kMaxImageSide = 16384;

/// obj_ids: a list of positive integers, or "all" (empty).
void read_obj_ids(const Ctx& ctx, const std::string& parent, const YAML::Node& map,
                  std::vector<int>& out) {
  const YAML::Node node = map["obj_ids"];
  if (!node) return;
  const std::string path = join(parent, "obj_ids");
  if (node.IsScalar() && node.Scalar() == "all") {
    out.clear();
    return;
  }
  if (!node.IsSequence() || node.size() == 0) {
    fail(ctx, path, node, "a non-empty list of object ids or 'all'");
  }
  std::vector<int> ids;
  for (const YAML::Node& item : node) {
    const long long id = as_integer(ctx, path, item);
    if (id < 1 || id > 999999) fail(ctx, path, item, "object ids in [1, 999999]");
    if (std::find(ids.begin(), ids.end(), id) != ids.end()) {
      fail(ctx, path, item, "each object id once");
    }
    ids.push_back(static_cast<int>(id));
  }
  out = ids;
}

// ---------------------------------------------------------------------------------------------

void read_targets(const Ctx& ctx, const YAML::Node& node, Recipe& r) {
  const std::string path = "targets";
  if (!node) throw_input_error(ctx.file, path, "a 'targets' map with at least 'models'", "missing");
  check_map(ctx, path, node, {"models", "obj_ids", "per_scene"});
  if (!node["models"]) fail(ctx, path + ".models", node, "the models folder of the targets");
  r.targets.models_dir = resolve_path(ctx, path + ".models", node["models"]);
  read_obj_ids(ctx, path, node, r.targets.obj_ids);
  read_int_range(ctx, path, node, "per_scene", r.targets.per_scene, 1, 1000);
}

void read_distractors(const Ctx& ctx, const YAML::Node& node, Recipe& r) {
  if (!node) return;
  const std::string path = "distractors";
  check_map(ctx, path, node,
            {"models", "obj_ids", "per_scene", "shapes", "shapes_per_scene", "shape_size_mm"});
  if (node["models"]) {
    r.has_distractor_models = true;
    r.distractor_models.models_dir = resolve_path(ctx, path + ".models", node["models"]);
    r.distractor_models.per_scene = {1, 3};
    read_obj_ids(ctx, path, node, r.distractor_models.obj_ids);
    read_int_range(ctx, path, node, "per_scene", r.distractor_models.per_scene, 0, 1000);
  } else {
    for (const char* key : {"obj_ids", "per_scene"}) {
      if (node[key]) fail(ctx, join(path, key), node[key], "distractors.models to go with it");
    }
  }
  if (const YAML::Node shapes = node["shapes"]) {
    const std::string shapes_path = path + ".shapes";
    if (!shapes.IsSequence() || shapes.size() == 0) {
      fail(ctx, shapes_path, shapes, "a non-empty list of box, cylinder, sphere, torus, cone");
    }
    r.procedural.shapes.clear();
    for (const YAML::Node& item : shapes) {
      r.procedural.shapes.push_back(parse_shape(as_string(ctx, shapes_path, item),
                                                ctx.file + ": " + where(shapes_path, item)));
    }
  }
  read_int_range(ctx, path, node, "shapes_per_scene", r.procedural.per_scene, 0, 1000);
  read_range(ctx, path, node, "shape_size_mm", r.procedural.size_mm, 1, 10000);
}

void read_room(const Ctx& ctx, const std::string& path, const YAML::Node& node, RoomSpec& room) {
  if (node.IsScalar()) {  // "room: false" turns it off
    bool enabled = true;
    if (!YAML::convert<bool>::decode(node, enabled)) fail(ctx, path, node, "a map or true/false");
    room.enabled = enabled;
    return;
  }
  check_map(ctx, path, node, {"size_mm", "wall_height_mm", "walls"});
  room.enabled = true;
  read_number(ctx, path, node, "size_mm", room.size_mm, 100, 100000);
  read_number(ctx, path, node, "wall_height_mm", room.wall_height_mm, 10, 100000);
  read_bool(ctx, path, node, "walls", room.walls);
}

void read_physics(const Ctx& ctx, const std::string& path, const YAML::Node& node, PhysicsSpec& p) {
  check_map(ctx, path, node,
            {"drop_area_mm", "drop_height_mm", "time_step_s", "min_time_s", "max_time_s",
             "rest_linear_mm_s", "rest_angular_deg_s", "check_interval_s", "friction",
             "restitution", "rolling_friction_mm", "spinning_friction_mm", "linear_damping",
             "angular_damping", "margin_mm", "solver_iterations", "max_penetration_mm"});
  read_number(ctx, path, node, "drop_area_mm", p.drop_area_mm, 1, 100000);
  read_range(ctx, path, node, "drop_height_mm", p.drop_height_mm, 0, 100000);
  read_number(ctx, path, node, "time_step_s", p.time_step_s, 1e-5, 0.1);
  read_number(ctx, path, node, "min_time_s", p.min_time_s, 0, 1000);
  read_number(ctx, path, node, "max_time_s", p.max_time_s, 0, 1000);
  if (p.max_time_s < p.min_time_s) {
    fail(ctx, path + ".max_time_s", node["max_time_s"] ? node["max_time_s"] : node,
         "max_time_s >= min_time_s (" + yaml::format_number(p.min_time_s) + ")");
  }
  read_number(ctx, path, node, "rest_linear_mm_s", p.rest_linear_mm_s, 0, 1e6);
  read_number(ctx, path, node, "rest_angular_deg_s", p.rest_angular_deg_s, 0, 1e6);
  read_number(ctx, path, node, "check_interval_s", p.check_interval_s, 1e-4, 100);
  read_number(ctx, path, node, "friction", p.friction, 0, 100);
  read_number(ctx, path, node, "rolling_friction_mm", p.rolling_friction_mm, 0, 1000);
  read_number(ctx, path, node, "spinning_friction_mm", p.spinning_friction_mm, 0, 1000);
  read_number(ctx, path, node, "restitution", p.restitution, 0, 1);
  read_number(ctx, path, node, "linear_damping", p.linear_damping, 0, 1);
  read_number(ctx, path, node, "angular_damping", p.angular_damping, 0, 1);
  read_number(ctx, path, node, "margin_mm", p.margin_mm, 0, 10);
  read_int(ctx, path, node, "solver_iterations", p.solver_iterations, 1, 1000);
  read_number(ctx, path, node, "max_penetration_mm", p.max_penetration_mm, 0, 1000);
}

void read_upright(const Ctx& ctx, const std::string& path, const YAML::Node& node, UprightSpec& u) {
  check_map(ctx, path, node,
            {"table", "table_width_mm", "table_depth_mm", "table_height_mm", "table_thickness_mm",
             "area_fraction", "min_spacing_mm"});
  read_bool(ctx, path, node, "table", u.table);
  read_number(ctx, path, node, "table_width_mm", u.table_width_mm, 10, 100000);
  read_number(ctx, path, node, "table_depth_mm", u.table_depth_mm, 10, 100000);
  read_number(ctx, path, node, "table_height_mm", u.table_height_mm, 10, 100000);
  read_number(ctx, path, node, "table_thickness_mm", u.table_thickness_mm, 1, 10000);
  read_number(ctx, path, node, "area_fraction", u.area_fraction, 0.01, 1);
  read_number(ctx, path, node, "min_spacing_mm", u.min_spacing_mm, 0, 10000);
}

void read_placement(const Ctx& ctx, const YAML::Node& node, Recipe& r) {
  if (!node) return;
  const std::string path = "placement";
  check_map(ctx, path, node, {"mode", "room", "physics", "upright", "flying"});
  PlacementSpec& p = r.placement;
  std::string mode = "physics";
  read_choice(ctx, path, node, "mode", mode, {"physics", "upright", "flying"});
  p.mode = mode == "physics"   ? PlacementMode::kPhysics
           : mode == "upright" ? PlacementMode::kUpright
                               : PlacementMode::kFlying;
  if (p.mode == PlacementMode::kFlying) {
    p.room.enabled = false;
    r.camera.elevation_deg = {-90, 90};  // flying scenes are seen from every direction
  }
  // A section for another mode is a key that nothing would use: an error, not a silent no-op.
  for (const char* section : {"physics", "upright", "flying"}) {
    if (node[section] && mode != section) {
      throw_input_error(ctx.file, where(join(path, section), node[section]),
                        "only with mode: " + std::string(section), "mode: " + mode);
    }
  }
  if (node["room"]) read_room(ctx, path + ".room", node["room"], p.room);
  if (node["physics"]) read_physics(ctx, path + ".physics", node["physics"], p.physics);
  if (node["upright"]) read_upright(ctx, path + ".upright", node["upright"], p.upright);
  if (const YAML::Node flying = node["flying"]) {
    check_map(ctx, path + ".flying", flying, {"spacing_mm"});
    read_number(ctx, path + ".flying", flying, "spacing_mm", p.flying.spacing_mm, 0, 10000);
  }
  if (p.mode == PlacementMode::kPhysics && !p.room.enabled) {
    fail(ctx, path + ".room", node["room"], "a room (physics drops need its floor)");
  }
}

Intrinsics read_intrinsics(const Ctx& ctx, const std::string& path, const YAML::Node& node,
                           std::string& name) {
  if (node.IsScalar()) {
    name = node.Scalar();
    return intrinsics_preset(name, ctx.file + ": " + where(path, node));
  }
  check_map(ctx, path, node, {"fx", "fy", "cx", "cy", "cam_K", "width", "height"});
  name = "custom";
  Intrinsics k;
  for (const char* key : {"width", "height"}) {
    if (!node[key]) fail(ctx, join(path, key), node, "the image " + std::string(key));
  }
  read_int(ctx, path, node, "width", k.width, 1, kMaxImageSide);
  read_int(ctx, path, node, "height", k.height, 1, kMaxImageSide);
  if (const YAML::Node cam_K = node["cam_K"]) {
    for (const char* key : {"fx", "fy", "cx", "cy"}) {
      if (node[key]) fail(ctx, join(path, key), node[key], "either cam_K or fx, fy, cx, cy");
    }
    if (!cam_K.IsSequence() || cam_K.size() != 9) {
      fail(ctx, path + ".cam_K", cam_K, "9 numbers (row-major 3x3 K)");
    }
    double values[9];
    for (int i = 0; i < 9; ++i) values[i] = as_number(ctx, path + ".cam_K", cam_K[i]);
    return Intrinsics::from_cam_K(values, k.width, k.height, ctx.file + ": " + path + ".cam_K");
  }
  for (const char* key : {"fx", "fy", "cx", "cy"}) {
    if (!node[key]) fail(ctx, join(path, key), node, "fx, fy, cx, cy (pixels) or cam_K");
  }
  read_number(ctx, path, node, "fx", k.fx, 1e-3, 1e7);
  read_number(ctx, path, node, "fy", k.fy, 1e-3, 1e7);
  read_number(ctx, path, node, "cx", k.cx, -1e6, 1e6);
  read_number(ctx, path, node, "cy", k.cy, -1e6, 1e6);
  return k;
}

void read_camera(const Ctx& ctx, const YAML::Node& node, Recipe& r) {
  if (!node) return;
  const std::string path = "camera";
  check_map(ctx, path, node,
            {"intrinsics", "image_size", "radius_mm", "elevation_deg", "roll_deg",
             "look_at_jitter_mm", "min_distance_mm", "max_attempts"});
  CameraSpec& c = r.camera;
  if (node["intrinsics"]) {
    c.intrinsics =
        read_intrinsics(ctx, path + ".intrinsics", node["intrinsics"], c.intrinsics_name);
  }
  if (const YAML::Node size = node["image_size"]) {
    const std::string size_path = path + ".image_size";
    if (!size.IsSequence() || size.size() != 2) fail(ctx, size_path, size, "[width, height]");
    const long long w = as_integer(ctx, size_path, size[0]);
    const long long h = as_integer(ctx, size_path, size[1]);
    if (w < 1 || h < 1 || w > kMaxImageSide || h > kMaxImageSide) {
      fail(ctx, size_path, size,
           "[width, height] in pixels, each in [1, " + std::to_string(kMaxImageSide) + "]");
    }
    c.intrinsics = resize_intrinsics(c.intrinsics, static_cast<int>(w), static_cast<int>(h));
  }
  read_range(ctx, path, node, "radius_mm", c.radius_mm, 1, 1e6);
  const bool flying = r.placement.mode == PlacementMode::kFlying;
  read_range(ctx, path, node, "elevation_deg", c.elevation_deg, flying ? -90 : 0, 90);
  read_range(ctx, path, node, "roll_deg", c.roll_deg, -180, 180);
  read_number(ctx, path, node, "look_at_jitter_mm", c.look_at_jitter_mm, 0, 1e5);
  read_number(ctx, path, node, "min_distance_mm", c.min_distance_mm, 0, 1e5);
  read_int(ctx, path, node, "max_attempts", c.max_attempts, 1, 100000);
}

void read_materials(const Ctx& ctx, const YAML::Node& node, Recipe& r) {
  if (!node) return;
  const std::string path = "materials";
  check_map(ctx, path, node,
            {"roughness", "metallic", "specular", "tint_jitter", "surface_images",
             "surface_image_probability", "surface_value", "surface_scale_mm", "surface_patterns"});
  MaterialRanges& m = r.materials.ranges;
  if (const YAML::Node patterns = node["surface_patterns"]) {
    const std::string key = join(path, "surface_patterns");
    if (!patterns.IsSequence() || patterns.size() == 0)
      fail(ctx, key, patterns, "a non-empty list of pattern names");
    for (size_t i = 0; i < patterns.size(); ++i) {
      if (!patterns[i].IsScalar()) fail(ctx, key, patterns[i], "a pattern name");
      m.patterns.push_back(parse_pattern(patterns[i].as<std::string>(),
                                         ctx.file + ": " + key + "[" + std::to_string(i) + "]"));
    }
  }
  read_float_range(ctx, path, node, "roughness", m.roughness_lo, m.roughness_hi, 0, 1);
  read_float_range(ctx, path, node, "metallic", m.metallic_lo, m.metallic_hi, 0, 1);
  read_float_range(ctx, path, node, "specular", m.specular_lo, m.specular_hi, 0, 1);
  read_float(ctx, path, node, "tint_jitter", m.tint_jitter, 0, 1);
  if (node["surface_images"]) {
    r.materials.surface_images =
        resolve_path(ctx, path + ".surface_images", node["surface_images"]);
  }
  read_float(ctx, path, node, "surface_image_probability", m.image_probability, 0, 1);
  read_float_range(ctx, path, node, "surface_value", m.value_lo, m.value_hi, 0, 1);
  read_float_range(ctx, path, node, "surface_scale_mm", m.scale_lo_mm, m.scale_hi_mm, 0.1, 1e5);
}

void read_lights(const Ctx& ctx, const YAML::Node& node, Recipe& r) {
  if (!node) return;
  const std::string path = "lights";
  check_map(ctx, path, node, {"area", "point", "color_jitter", "environment"});
  LightSpec& l = r.lights;
  if (const YAML::Node area = node["area"]) {
    const std::string p = path + ".area";
    check_map(ctx, p, area, {"count", "size_mm", "height_mm", "radiance"});
    read_int_range(ctx, p, area, "count", l.area_count, 0, 64);
    read_range(ctx, p, area, "size_mm", l.area_size_mm, 1, 1e5);
    read_range(ctx, p, area, "height_mm", l.area_height_mm, 1, 1e5);
    read_range(ctx, p, area, "radiance", l.area_radiance, 0, 1e6);
  }
  if (const YAML::Node point = node["point"]) {
    const std::string p = path + ".point";
    check_map(ctx, p, point, {"count", "intensity", "radius_mm", "elevation_deg"});
    read_int_range(ctx, p, point, "count", l.point_count, 0, 64);
    read_range(ctx, p, point, "intensity", l.point_intensity, 0, 1e6);
    read_range(ctx, p, point, "radius_mm", l.point_radius_mm, 1, 1e6);
    read_range(ctx, p, point, "elevation_deg", l.point_elevation_deg, -90, 90);
  }
  read_number(ctx, path, node, "color_jitter", l.color_jitter, 0, 1);
  read_range(ctx, path, node, "environment", l.environment, 0, 1e6);
}

void read_render(const Ctx& ctx, const YAML::Node& node, Recipe& r) {
  if (!node) return;
  const std::string path = "render";
  check_map(ctx, path, node,
            {"shading", "spp", "indirect_bounce", "shadows", "area_light_samples", "exposure",
             "tone_map", "adaptive_threshold", "adaptive_min_samples", "analytic_diffuse",
             "specular_mis", "solid_angle_sampling", "progressive_samples", "labels",
             "label_version", "label_compression", "pixel_convention"});
  RenderSpec& s = r.render;
  std::string shading = s.pbr ? "pbr" : "simple";
  read_choice(ctx, path, node, "shading", shading, {"pbr", "simple"});
  s.pbr = shading == "pbr";
  read_int(ctx, path, node, "spp", s.pbr_options.samples_per_pixel, 1, 4096);
  read_bool(ctx, path, node, "indirect_bounce", s.pbr_options.indirect_bounce);
  read_bool(ctx, path, node, "shadows", s.pbr_options.shadows);
  read_int(ctx, path, node, "area_light_samples", s.pbr_options.area_light_samples, 1, 256);
  read_float(ctx, path, node, "exposure", s.pbr_options.exposure, 0, 1e6);
  read_float(ctx, path, node, "adaptive_threshold", s.pbr_options.adaptive_threshold, 0, 1);
  read_int(ctx, path, node, "adaptive_min_samples", s.pbr_options.adaptive_min_samples, 2, 4096);
  read_bool(ctx, path, node, "analytic_diffuse", s.pbr_options.analytic_diffuse);
  read_bool(ctx, path, node, "specular_mis", s.pbr_options.specular_mis);
  read_bool(ctx, path, node, "solid_angle_sampling", s.pbr_options.solid_angle_sampling);
  read_bool(ctx, path, node, "progressive_samples", s.pbr_options.progressive_samples);
  std::string tone = "aces";
  read_choice(ctx, path, node, "tone_map", tone, {"aces", "reinhard", "clamp"});
  s.pbr_options.tone_map = tone == "aces"       ? ToneMap::kAces
                           : tone == "reinhard" ? ToneMap::kReinhard
                                                : ToneMap::kClamp;
  read_bool(ctx, path, node, "labels", s.write_labels);
  int label_version = static_cast<int>(s.label_format);
  read_int(ctx, path, node, "label_version", label_version, 1, 4);
  s.label_format = parse_label_format(label_version, join(path, "label_version"));
  std::string compression = to_string(s.label_compression);
  read_choice(ctx, path, node, "label_compression", compression, {"fast", "small"});
  s.label_compression = parse_label_compression(compression, join(path, "label_compression"));
  std::string pixels = pixel_convention_name(s.bop_pixels);
  read_choice(ctx, path, node, "pixel_convention", pixels, {"opencv", "bop-toolkit"});
  s.bop_pixels = parse_pixel_convention(pixels, join(path, "pixel_convention"));
  if (!s.pbr) {
    for (const char* key :
         {"spp", "indirect_bounce", "shadows", "area_light_samples", "exposure", "tone_map",
          "adaptive_threshold", "adaptive_min_samples", "analytic_diffuse", "specular_mis",
          "solid_angle_sampling", "progressive_samples"}) {
      if (node[key]) fail(ctx, join(path, key), node[key], "only with shading: pbr");
    }
  }
}

// The DepthNoiseModel fields a recipe may override, by name.
const std::vector<std::pair<std::string, double DepthNoiseModel::*>>& depth_fields() {
  static const std::vector<std::pair<std::string, double DepthNoiseModel::*>> fields = {
      {"lateral_sigma_px", &DepthNoiseModel::lateral_sigma_px},
      {"grazing_start_deg", &DepthNoiseModel::grazing_start_deg},
      {"grazing_end_deg", &DepthNoiseModel::grazing_end_deg},
      {"dark_threshold", &DepthNoiseModel::dark_threshold},
      {"dark_dropout", &DepthNoiseModel::dark_dropout},
      {"specular_threshold", &DepthNoiseModel::specular_threshold},
      {"specular_dropout", &DepthNoiseModel::specular_dropout},
      {"random_dropout", &DepthNoiseModel::random_dropout},
      {"axial_bias_mm", &DepthNoiseModel::axial_bias_mm},
      {"axial_bias_per_m", &DepthNoiseModel::axial_bias_per_m},
      {"axial_sigma0_mm", &DepthNoiseModel::axial_sigma0_mm},
      {"axial_sigma1_mm_per_m", &DepthNoiseModel::axial_sigma1_mm_per_m},
      {"axial_sigma2_mm_per_m2", &DepthNoiseModel::axial_sigma2_mm_per_m2},
      {"axial_ref_m", &DepthNoiseModel::axial_ref_m},
      {"axial_angle_mm", &DepthNoiseModel::axial_angle_mm},
      {"disparity_step_px", &DepthNoiseModel::disparity_step_px},
      {"baseline_mm", &DepthNoiseModel::baseline_mm},
      {"depth_step_mm", &DepthNoiseModel::depth_step_mm},
      {"min_depth_mm", &DepthNoiseModel::min_depth_mm},
      {"max_depth_mm", &DepthNoiseModel::max_depth_mm},
  };
  return fields;
}

DepthNoiseModel depth_preset(const Ctx& ctx, const std::string& path, const YAML::Node& node,
                             bool& enabled) {
  const std::string name = as_string(ctx, path, node);
  enabled = name != "none";
  if (name == "structured_light") return DepthNoiseModel::structured_light();
  if (name == "time_of_flight") return DepthNoiseModel::time_of_flight();
  if (name == "none") return DepthNoiseModel::none();
  fail(ctx, path, node, "one of structured_light, time_of_flight, none");
}

void read_sensor(const Ctx& ctx, const YAML::Node& node, Recipe& r) {
  if (!node) return;
  const std::string path = "sensor";
  check_map(ctx, path, node, {"depth", "color"});
  SensorSpec& s = r.sensor;
  if (const YAML::Node depth = node["depth"]) {
    const std::string p = path + ".depth";
    if (depth.IsScalar()) {
      s.depth = depth_preset(ctx, p, depth, s.depth_noise);
    } else {
      std::vector<std::string> allowed = {"model"};
      for (const auto& field : depth_fields()) allowed.push_back(field.first);
      check_map(ctx, p, depth, allowed);
      if (depth["model"]) s.depth = depth_preset(ctx, p + ".model", depth["model"], s.depth_noise);
      s.depth_noise = s.depth_noise || !depth["model"];
      for (const auto& [key, member] : depth_fields()) {
        read_number(ctx, p, depth, key, s.depth.*member, -1e6, 1e6);
        if (depth[key] && key.find("bias") == std::string::npos && s.depth.*member < 0) {
          fail(ctx, join(p, key), depth[key], "a number >= 0");
        }
      }
      if (s.depth.grazing_end_deg < s.depth.grazing_start_deg) {
        fail(ctx, p, depth, "grazing_end_deg >= grazing_start_deg");
      }
      if (s.depth.max_depth_mm < s.depth.min_depth_mm) {
        fail(ctx, p, depth, "max_depth_mm >= min_depth_mm");
      }
    }
  }
  if (const YAML::Node color = node["color"]) {
    const std::string p = path + ".color";
    check_map(ctx, p, color, {"noise_sigma", "shot_noise", "blur_sigma_px", "jpeg_quality"});
    read_range(ctx, p, color, "noise_sigma", s.color_noise_sigma, 0, 255);
    read_range(ctx, p, color, "shot_noise", s.shot_noise, 0, 255);
    read_range(ctx, p, color, "blur_sigma_px", s.blur_sigma_px, 0, 100);
    read_int_range(ctx, p, color, "jpeg_quality", s.jpeg_quality, 0, 100);
    if (s.jpeg_quality.min == 0 && s.jpeg_quality.max > 0) {
      fail(ctx, p + ".jpeg_quality", color["jpeg_quality"],
           "0 (off) or a quality range within [1, 100]");
    }
  }
}

}  // namespace

Recipe parse_recipe(const std::string& yaml_text, const fs::path& file) {
  Ctx ctx{file.string(), file.parent_path()};
  const YAML::Node root = yaml::parse(ctx, yaml_text);
  if (!root || root.IsNull())
    throw_input_error(ctx.file, "", "a recipe (a map of keys)", "an empty file");
  if (!root.IsMap()) fail(ctx, "recipe", root, "a recipe (a map of keys)");
  check_map(ctx, "", root,
            {"seed", "split", "scenes", "views", "depth_scale", "anchors", "targets", "distractors",
             "placement", "camera", "materials", "lights", "render", "sensor"});
  Recipe r;
  r.file = file;
  if (const YAML::Node seed = root["seed"]) {
    const long long value = as_integer(ctx, "seed", seed);
    if (value < 0) fail(ctx, "seed", seed, "an integer >= 0");
    r.seed = static_cast<uint64_t>(value);
  }
  if (const YAML::Node split = root["split"]) {
    r.split = as_string(ctx, "split", split);
    if (!is_plain_folder_name(r.split))
      fail(ctx, "split", split, "a folder name (letters, digits, _ - .)");
  }
  read_int(ctx, "", root, "scenes", r.scenes, 1, 100000000);
  read_int(ctx, "", root, "views", r.views, 1, 1000000);
  read_number(ctx, "", root, "depth_scale", r.depth_scale, 1e-6, 1e6);
  read_int(ctx, "", root, "anchors", r.anchors, 1, 256);
  read_targets(ctx, root["targets"], r);
  read_distractors(ctx, root["distractors"], r);
  read_placement(ctx, root["placement"], r);  // before camera: the mode sets camera defaults
  read_camera(ctx, root["camera"], r);
  read_materials(ctx, root["materials"], r);
  read_lights(ctx, root["lights"], r);
  read_render(ctx, root["render"], r);
  read_sensor(ctx, root["sensor"], r);
  return r;
}

Recipe load_recipe(const fs::path& file) {
  if (!fs::is_regular_file(file)) throw_input_error(file.string(), "", "a recipe file", "missing");
  return parse_recipe(read_file(file), file);
}

}  // namespace rdpn
