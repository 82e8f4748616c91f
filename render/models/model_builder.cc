// The model builder (model_builder.h): collecting the inputs, assigning obj_ids, the symmetries
// file, and building each model (mesh, models_info, symmetries, anchors).
#include "render/models/model_builder.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <exception>
#include <regex>
#include <set>

#include "render/geometry/anchors.h"
#include "render/models/ascii_case.h"
#include "render/models/mesh_files.h"
#include "render/util/error.h"
#include "render/util/json_io.h"

namespace rdpn {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

const std::set<std::string>& mesh_extensions() {
  static const std::set<std::string> extensions = {".ply", ".obj", ".gltf", ".glb", ".stl"};
  return extensions;
}

std::optional<int> id_from_name(const fs::path& file) {
  static const std::regex pattern("obj_([0-9]{1,9})");
  std::smatch match;
  const std::string stem = file.stem().string();
  if (std::regex_match(stem, match, pattern)) return std::stoi(match[1].str());
  return std::nullopt;
}

void add_bop_folder(const fs::path& dir, std::vector<ModelSource>& sources) {
  const fs::path info_file = dir / "models_info.json";
  const json document = read_json(info_file);
  if (!document.is_object()) {
    throw_input_error(info_file.string(), "", "an object keyed by obj_id", document.type_name());
  }
  for (const auto& item : document.items()) {
    ModelSource source;
    source.id = parse_int_key(item.key(), info_file.string());
    source.file = dir / model_file_name(*source.id);
    source.id_origin = "models_info.json";
    ModelSymmetries symmetries;
    read_symmetries_json(item.value(), info_file.string() + ": \"" + item.key() + "\"", symmetries);
    source.symmetries = symmetries;
    if (!fs::exists(source.file)) {
      throw_input_error(source.file.string(), "",
                        "the model of obj_id " + item.key() + " listed in " + info_file.string(),
                        "no such file");
    }
    sources.push_back(std::move(source));
  }
}

std::vector<ModelSource> collect_sources(const std::vector<std::string>& inputs) {
  std::vector<ModelSource> sources;
  for (const std::string& input : inputs) {
    const fs::path path(input);
    if (!fs::exists(path)) {
      throw_input_error("--in " + input, "", "an existing CAD file or folder", "no such file");
    }
    if (fs::is_directory(path)) {
      if (fs::exists(path / "models_info.json")) {
        add_bop_folder(path, sources);
        continue;
      }
      std::vector<fs::path> files;
      for (const auto& entry : fs::directory_iterator(path)) {
        if (entry.is_regular_file() &&
            mesh_extensions().count(lowercase_ascii(entry.path().extension().string()))) {
          files.push_back(entry.path());
        }
      }
      if (files.empty()) {
        throw_input_error("--in " + input, "",
                          "a folder with .ply, .obj, .gltf, .glb or .stl files (or a BOP models "
                          "folder with models_info.json)",
                          "none");
      }
      for (const fs::path& file : files) sources.push_back({file, id_from_name(file), "", {}, 0});
      continue;
    }
    if (!mesh_extensions().count(lowercase_ascii(path.extension().string()))) {
      throw_input_error("--in " + input, "", "a .ply, .obj, .gltf, .glb or .stl file",
                        "\"" + path.extension().string() + "\"");
    }
    sources.push_back({path, id_from_name(path), "", {}, 0});
  }
  // The same file named twice counts once.
  std::set<fs::path> seen;
  std::vector<ModelSource> unique;
  for (ModelSource& source : sources) {
    std::error_code error;
    fs::path canonical = fs::weakly_canonical(source.file, error);
    if (error) canonical = fs::absolute(source.file);
    if (seen.insert(canonical).second) unique.push_back(std::move(source));
  }
  return unique;
}

void assign_ids(std::vector<ModelSource>& sources) {
  std::map<int, const ModelSource*> taken;
  for (ModelSource& source : sources) {
    if (!source.id) continue;
    if (source.id_origin.empty()) source.id_origin = "from the file name";
    const auto [it, inserted] = taken.emplace(*source.id, &source);
    if (!inserted) {
      throw_input_error(
          source.file.string(), "obj_id", "ids that differ between input models",
          std::to_string(*source.id) + ", also the id of " + it->second->file.string());
    }
    source.obj_id = *source.id;
  }
  std::vector<ModelSource*> unnamed;
  for (ModelSource& source : sources) {
    if (!source.id) unnamed.push_back(&source);
  }
  std::stable_sort(unnamed.begin(), unnamed.end(), [](const ModelSource* a, const ModelSource* b) {
    const std::string name_a = a->file.filename().string(), name_b = b->file.filename().string();
    return name_a != name_b ? name_a < name_b : a->file.string() < b->file.string();
  });
  int next = 1;
  for (ModelSource* source : unnamed) {
    while (taken.count(next)) ++next;
    source->obj_id = next;
    source->id_origin = "assigned";
    taken.emplace(next, source);
  }
  std::sort(sources.begin(), sources.end(),
            [](const ModelSource& a, const ModelSource& b) { return a.obj_id < b.obj_id; });
}

/// Throws rdpn::Error naming `file` unless the mesh has a surface: some triangle of non-zero area
/// (a model without one is never hit by a ray, and one whose vertices coincide has diameter 0,
/// the unit of ADD(-S)).
void check_has_surface(const fs::path& file, const TriangleMesh& mesh, double diameter_mm) {
  double twice_area = 0;
  for (const auto& face : mesh.faces) {
    const Eigen::Vector3d a = mesh.vertices_mm[face[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices_mm[face[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices_mm[face[2]].cast<double>();
    twice_area += (b - a).cross(c - a).norm();
  }
  if (twice_area > 0 && diameter_mm > 0) return;
  throw_input_error(file.string(), "", "a model with a surface (triangles of non-zero area)",
                    std::to_string(mesh.faces.size()) + " triangles of zero area over " +
                        std::to_string(mesh.vertices_mm.size()) + " vertices, diameter " +
                        std::to_string(diameter_mm) + " mm");
}

void build_model(const ModelSource& source, LengthUnit unit, double scale,
                 const ModelBuildOptions& options, const std::map<int, json>& given_symmetries,
                 ObjectModel& model) {
  model.obj_id = source.obj_id;
  model.mesh = import_mesh(source.file, unit);
  model.info = compute_model_info(model.mesh);
  check_has_surface(source.file, model.mesh, model.info.diameter_mm);
  // Carried from a BOP models folder: translations scaled to mm.
  if (source.symmetries) model.info.symmetries = scaled_symmetries(*source.symmetries, scale);
  if (const auto given = given_symmetries.find(source.obj_id); given != given_symmetries.end()) {
    // Each symmetries_* key the file gives replaces the model's (validated above).
    read_symmetries_json(given->second, options.symmetries, model.info.symmetries);
  }
  try {
    model.anchors = compute_anchors(model.mesh, options.anchors);
  } catch (const Error& error) {
    throw Error(source.file.string() + ": " + error.what());
  }
}

// The entries of the symmetries file by obj_id; every key must be the obj_id of an input.
std::map<int, json> read_given_symmetries(const std::string& name,
                                          const std::vector<ModelSource>& sources) {
  std::map<int, json> given_symmetries;
  const json document = read_json(name);
  if (!document.is_object()) {
    throw_input_error(name, "", "an object keyed by obj_id (as models_info.json)",
                      document.type_name());
  }
  std::string known;
  for (const ModelSource& source : sources) {
    known += (known.empty() ? "" : ", ") + std::to_string(source.obj_id);
  }
  for (const auto& item : document.items()) {
    const int id = parse_int_key(item.key(), name);
    const bool present =
        std::any_of(sources.begin(), sources.end(),
                    [id](const ModelSource& source) { return source.obj_id == id; });
    if (!present) {
      throw_input_error(name, "key \"" + item.key() + "\"",
                        "the obj_id of an input model (" + known + ")", item.key());
    }
    ModelSymmetries check;
    read_symmetries_json(item.value(), name + ": \"" + item.key() + "\"", check);
    given_symmetries[id] = item.value();
  }
  return given_symmetries;
}

}  // namespace

ModelBuildPlan plan_model_build(const ModelBuildOptions& options) {
  ModelBuildPlan plan;
  plan.sources = collect_sources(options.inputs);
  assign_ids(plan.sources);
  if (!options.symmetries.empty()) {
    plan.given_symmetries = read_given_symmetries(options.symmetries, plan.sources);
  }
  return plan;
}

ObjectDb build_object_db(const ModelBuildPlan& plan, const ModelBuildOptions& options) {
  const std::vector<ModelSource>& sources = plan.sources;
  const double scale = options.unit == LengthUnit::kMetre        ? 1000.0
                       : options.unit == LengthUnit::kCentimetre ? 10.0
                                                                 : 1.0;
  std::vector<ObjectModel> models(sources.size());
  std::vector<std::exception_ptr> errors(sources.size());
  tbb::parallel_for(size_t{0}, sources.size(), [&](size_t i) {
    try {
      build_model(sources[i], options.unit, scale, options, plan.given_symmetries, models[i]);
    } catch (...) {
      errors[i] = std::current_exception();  // reported in id order, whatever the timing
    }
  });
  for (const auto& error : errors) {
    if (error) std::rethrow_exception(error);
  }

  ObjectDb db;
  for (ObjectModel& model : models) db.add(std::move(model));
  return db;
}

}  // namespace rdpn
