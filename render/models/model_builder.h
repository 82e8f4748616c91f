#pragma once
// The model builder behind `rdpn-render models`: input meshes (CAD files or BOP models folders)
// -> the object database of a BOP models folder (ObjectDb; ObjectDb::save writes the folder:
// obj_{id:06d}.ply, models_info.json, anchors.json, textures beside the PLYs).
//
// Units and frames: input lengths are in ModelBuildOptions::unit (mm, cm or m) and every output
// length is in millimetres (meshes, models_info.json, symmetry translations, anchors). Each model
// keeps the object frame of its file (no re-centring, no re-orienting); anchors are in that frame.
//
// Ids: obj_000123.* gives obj_id 123, a BOP models folder gives its models_info.json keys; the
// other inputs get 1, 2, 3, ... (ids not taken), in file-name order. Two inputs with one id are an
// error; the same file named twice counts once.
//
// Per model: the mesh (import_mesh, mesh_files.h), models_info (compute_model_info: diameter
// and bbox), the symmetries (carried from a BOP models folder, translations scaled to mm; each
// symmetries_* key of the symmetries file, in mm, replaces the model's) and K anchors
// (compute_anchors: farthest point sampling from the vertex farthest from the bbox centre).
//
// Errors are rdpn::Error naming the file (an input is named as "--in INPUT").
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "render/models/mesh_files.h"
#include "render/models/object_db.h"

namespace rdpn {

struct ModelBuildOptions {
  // CAD files (.ply .obj .gltf .glb .stl), folders of them, or BOP models folders (with
  // models_info.json: their obj_ids and symmetries are kept).
  std::vector<std::string> inputs;
  LengthUnit unit = LengthUnit::kMillimetre;  // of the input files
  int anchors = 32;                           // K per object, 1..kMaxAnchors
  std::string symmetries;  // optional models_info.json-like file: symmetries by obj_id (mm)
};

/// One input model and the obj_id it gets.
struct ModelSource {
  std::filesystem::path file;
  std::optional<int> id;                      // from obj_000123.* or a BOP models_info.json key
  std::string id_origin;                      // how the id was found, for the printed mapping
  std::optional<ModelSymmetries> symmetries;  // from a BOP models folder (in its units)
  int obj_id = 0;
};

/// The inputs of a build, resolved before any mesh is read.
struct ModelBuildPlan {
  std::vector<ModelSource> sources;                // sorted by obj_id
  std::map<int, nlohmann::json> given_symmetries;  // the symmetries file's entries, by obj_id
};

/// Finds the input models, gives each its obj_id and reads (and validates) the symmetries file:
/// its keys must be obj_ids of the inputs. Reads no mesh.
ModelBuildPlan plan_model_build(const ModelBuildOptions& options);

/// Imports and completes every model of `plan` (in parallel); the object database of the models
/// folder. When models fail, the error of the lowest obj_id is thrown, whatever the timing.
ObjectDb build_object_db(const ModelBuildPlan& plan, const ModelBuildOptions& options);

}  // namespace rdpn
