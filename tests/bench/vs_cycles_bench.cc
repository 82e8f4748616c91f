// rdpn-render's half of scripts/bench_vs_cycles.sh: the LM-O frame of lmo_bench_scene.h (with a
// constant-colour floor, which Blender's Principled BSDF reproduces) exported for Blender and
// rendered by the PBR renderer at a ladder of sampling settings and at a reference sample count,
// with the plain sRGB curve as display transform (ToneMap::kClamp: Blender's "Standard").
//
//   rdpn_bench_vs_cycles OUT_DIR [lmo_dir=../shared/data/lmo] [threads=2] [ref_spp=1024] [rounds=3]
//
// Writes into OUT_DIR:
//   scene.json          the frame for scripts/cycles_render.py: camera intrinsics, the models'
//                       PLY files, every instance's pose (camera frame, mm) and material, the
//                       floor, the lights and the environment
//   rdpn_<name>.png     each setting's image; rdpn_ref_bounce.png / rdpn_ref_direct.png the
//                       references (ref_spp samples, no adaptive sampling, another seed) with
//                       and without the indirect bounce
//   rdpn.json           per setting: samples, adaptive threshold, bounce, wall seconds (median over
//                       rounds) and the reference it is compared with
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "render/util/atomic_file.h"
#include "tests/bench/bench_stats.h"
#include "tests/bench/lmo_bench_scene.h"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

namespace {

json vec(const Eigen::Vector3d& v) {
  return json::array({v.x(), v.y(), v.z()});
}
json vec(const Eigen::Vector3f& v) {
  return json::array({v.x(), v.y(), v.z()});
}

json rotation(const Eigen::Matrix3d& R) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back(json::array({R(r, 0), R(r, 1), R(r, 2)}));
  return rows;
}

json material_json(const rdpn::Material& m) {
  return {{"vertex_colors", m.albedo == rdpn::AlbedoSource::kMesh},
          {"base_color", vec(m.base_color)},
          {"tint", vec(m.tint)},
          {"roughness", m.roughness},
          {"metallic", m.metallic},
          {"specular", m.specular}};
}

json scene_json(const rdpn::bench::LmoBenchScene& scene, const fs::path& lmo) {
  const rdpn::Intrinsics& K = scene.camera;
  json out;
  out["camera"] = {{"fx", K.fx},
                   {"fy", K.fy},
                   {"cx", K.cx},
                   {"cy", K.cy},
                   {"width", K.width},
                   {"height", K.height},
                   {"pixel_centre", "opencv"}};
  out["instances"] = json::array();
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const rdpn::GtInstance& instance = scene.instances[i];
    char name[32];
    std::snprintf(name, sizeof(name), "obj_%06d.ply", instance.obj_id);
    out["instances"].push_back({{"obj_id", instance.obj_id},
                                {"ply", fs::absolute(lmo / "models" / name).string()},
                                {"R", rotation(instance.cam_from_obj.R)},
                                {"t_mm", vec(instance.cam_from_obj.t_mm)},
                                {"material", material_json(scene.materials[i])}});
  }
  const rdpn::ExtraInstance& floor = scene.extras.at(0);
  out["floor"] = {{"R", rotation(floor.cam_from_obj.R)},
                  {"t_mm", vec(floor.cam_from_obj.t_mm)},
                  {"size_mm", json::array({floor.scale.x(), floor.scale.y()})},
                  {"material", material_json(scene.materials.back())}};
  out["area_lights"] = json::array();
  for (const rdpn::AreaLight& light : scene.lighting.area_lights) {
    out["area_lights"].push_back({{"corner_mm", vec(light.corner_cam_mm)},
                                  {"edge_u_mm", vec(light.edge_u_mm)},
                                  {"edge_v_mm", vec(light.edge_v_mm)},
                                  {"radiance", vec(light.radiance)}});
  }
  out["point_lights"] = json::array();
  for (const rdpn::PointLight& light : scene.lighting.point_lights) {
    out["point_lights"].push_back({{"position_mm", vec(light.position_cam_mm)},
                                   {"intensity", light.intensity},
                                   {"color", vec(light.color)}});
  }
  out["environment"] = vec(scene.lighting.environment);
  out["units"] = "mm, OpenCV camera frame (x right, y down, z forward); radiance linear RGB";
  return out;
}

struct Setting {
  std::string name;
  rdpn::PbrOptions options;
};

rdpn::PbrOptions options_of(int spp, float adaptive, bool bounce, int min_samples = 2) {
  rdpn::PbrOptions o;
  o.samples_per_pixel = spp;
  o.adaptive_threshold = adaptive;
  o.adaptive_min_samples = min_samples;
  o.indirect_bounce = bounce;
  o.tone_map = rdpn::ToneMap::kClamp;  // the sRGB curve alone: Blender's "Standard" view
  return o;
}

}  // namespace

int main(int argc, char** argv) try {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: rdpn_bench_vs_cycles OUT_DIR [lmo_dir] [threads] [ref_spp] [rounds]\n");
    return 2;
  }
  const fs::path out_dir = argv[1];
  const fs::path lmo = argc > 2 ? fs::path(argv[2]) : fs::path("../shared/data/lmo");
  const int threads = argc > 3 ? std::stoi(argv[3]) : 2;
  const int ref_spp = argc > 4 ? std::stoi(argv[4]) : 1024;
  const int rounds = argc > 5 ? std::stoi(argv[5]) : 3;
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  const rdpn::bench::LmoBenchScene scene(lmo, true);
  fs::create_directories(out_dir);
  rdpn::write_file_atomic(out_dir / "scene.json", scene_json(scene, lmo).dump(1) + "\n");

  // The settings' images use frame seed 1, the references seed 2: independent samples.
  auto render = [&](const rdpn::PbrOptions& options, uint64_t seed = 1) {
    return scene.pbr->render(scene.camera, scene.instances, scene.extras, scene.materials,
                             scene.lighting, options, seed);
  };
  for (const bool bounce : {true, false}) {
    const cv::Mat reference = render(options_of(ref_spp, 0.f, bounce), 2);
    cv::imwrite((out_dir / (bounce ? "rdpn_ref_bounce.png" : "rdpn_ref_direct.png")).string(),
                reference);
  }
  // The ladder: direct light (the lmo_pbr recipe's setting and around it) and with a bounce
  // (the nearest to Cycles' 3 bounces).
  std::vector<Setting> settings;
  for (const bool bounce : {false, true}) {
    const std::string suffix = bounce ? "_bounce" : "_direct";
    for (int spp : {4, 8, 16, 24, 32, 48, 64}) {
      settings.push_back({"spp" + std::to_string(spp) + suffix, options_of(spp, 0.f, bounce)});
    }
    settings.push_back({"ad16" + suffix, options_of(16, 0.025f, bounce, 2)});
    settings.push_back({"ad32t01" + suffix, options_of(32, 0.01f, bounce, 2)});
    settings.push_back({"ad32t008m4" + suffix, options_of(32, 0.008f, bounce, 4)});
    settings.push_back({"ad48t007m4" + suffix, options_of(48, 0.007f, bounce, 4)});
    settings.push_back({"ad64t005" + suffix, options_of(64, 0.005f, bounce, 2)});
    settings.push_back({"ad64t005m8" + suffix, options_of(64, 0.005f, bounce, 8)});
    settings.push_back({"ad128t003m16" + suffix, options_of(128, 0.003f, bounce, 16)});
  }
  json results = json::array();
  for (const Setting& setting : settings) {
    std::vector<double> seconds;
    cv::Mat image;
    for (int round = 0; round < rounds; ++round) {
      const auto start = Clock::now();
      image = render(setting.options);
      seconds.push_back(std::chrono::duration<double>(Clock::now() - start).count());
    }
    cv::imwrite((out_dir / ("rdpn_" + setting.name + ".png")).string(), image);
    const double median_seconds = rdpn::bench::median(seconds);
    results.push_back({{"name", setting.name},
                       {"spp", setting.options.samples_per_pixel},
                       {"adaptive", setting.options.adaptive_threshold},
                       {"bounce", setting.options.indirect_bounce},
                       {"seconds", median_seconds},
                       {"reference", setting.options.indirect_bounce ? "rdpn_ref_bounce.png"
                                                                     : "rdpn_ref_direct.png"}});
    std::fprintf(stderr, "rdpn %-16s %8.3f s\n", setting.name.c_str(), median_seconds);
  }
  rdpn::write_file_atomic(
      out_dir / "rdpn.json",
      json{{"threads", threads}, {"ref_spp", ref_spp}, {"settings", results}}.dump(1) + "\n");
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "rdpn_bench_vs_cycles: %s\n", e.what());
  return 1;
}
