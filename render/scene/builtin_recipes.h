#pragma once
// Recipes made in code rather than read from a file. `rdpn-render scenes --models DIR` (no
// --recipe) renders the built-in flying recipe: the same pipeline as every recipe file
// (render/dataset/recipe_dataset.h), with its few knobs given as options.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "render/scene/recipe.h"

namespace rdpn {

/// The knobs of the built-in flying recipe (the scenes command's flags).
struct FlyingRecipeOptions {
  std::filesystem::path models_dir;  // BOP models folder of the targets
  std::vector<int> obj_ids;          // empty: every object of the folder
  IntRange objects{3, 6};            // objects per scene, drawn without replacement
  int views = 4;                     // camera views per scene
  int scenes = 2;                    // scene ids 0 .. scenes - 1
  std::string split = "train_synt";
  uint64_t seed = 0;
  double depth_scale = 0.1;  // depth PNG: depth_mm = value * depth_scale
  int anchors = 0;           // K; 0: anchors.json's, or 32 for folders without one
};

/// Flying scenes: the objects at random orientations in a ball (bounding spheres 10 mm apart),
/// no room, no distractors, seen from every direction (elevation -90..90 deg, any roll) at
/// 550-1000 mm by the LM-O camera; the simple shading of shading.h, clean depth. Throws
/// rdpn::Error naming the option for a value out of range.
Recipe flying_recipe(const FlyingRecipeOptions& options);

}  // namespace rdpn
