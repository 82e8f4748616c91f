#pragma once
// Renders a BOP split of flying scenes (scene_sampler.h): every scene independent, addressed by
// (seed, scene id), written to a temporary folder and renamed when complete; scenes that are
// already complete are skipped, so an interrupted run resumes where it stopped.
#include <cstdint>
#include <filesystem>
#include <string>

#include "render/geometry/camera.h"
#include "render/scene/scene_sampler.h"

namespace rdpn {

class Progress;

struct FlyingDatasetOptions {
  std::filesystem::path models_dir;   // BOP models folder (object_db.h)
  std::filesystem::path dataset_dir;  // DATASET: camera.json and DATASET/SPLIT are written
  std::string split = "train_synt";
  int first_scene = 0;
  int scene_count = 2;
  FlyingSceneOptions scene;
  Intrinsics camera = Intrinsics::lmo();
  double depth_scale = 0.1;  // depth PNG: depth_mm = value * depth_scale
  uint64_t seed = 0;
  int anchors_k = 32;  // used only when the models folder has no anchors.json
};

struct DatasetRunSummary {
  int scenes_rendered = 0;
  int scenes_skipped = 0;  // already complete
  int images = 0;          // images rendered by this run
};

DatasetRunSummary render_flying_dataset(const FlyingDatasetOptions& options,
                                        Progress* progress = nullptr);

}  // namespace rdpn
