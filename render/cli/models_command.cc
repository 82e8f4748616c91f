// rdpn-render models: CAD files (or BOP models folders) -> a BOP models folder with
// models_info.json and anchors.json.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "render/cli/commands.h"
#include "render/geometry/mesh.h"
#include "render/models/object_db.h"
#include "render/util/error.h"
#include "render/util/json_io.h"

namespace rdpn::cli {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

struct ModelsOptions {
  std::vector<std::string> inputs;
  std::string out;
  std::string units = "mm";
  int anchors = 32;
  std::string symmetries;
};

struct Source {
  fs::path file;
  std::optional<int> id;                // from obj_000123.* or a BOP models_info.json key
  std::string id_origin;                // how the id was found, for the printed mapping
  std::optional<ModelInfo> symmetries;  // from a BOP models folder (in its units)
  int obj_id = 0;
};

const std::set<std::string>& mesh_extensions() {
  static const std::set<std::string> extensions = {".ply", ".obj", ".gltf", ".glb", ".stl"};
  return extensions;
}

std::string lower_extension(const fs::path& file) {
  std::string ext = file.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

std::optional<int> id_from_name(const fs::path& file) {
  static const std::regex pattern("obj_([0-9]{1,9})");
  std::smatch match;
  const std::string stem = file.stem().string();
  if (std::regex_match(stem, match, pattern)) return std::stoi(match[1].str());
  return std::nullopt;
}

void add_bop_folder(const fs::path& dir, std::vector<Source>& sources) {
  const fs::path info_file = dir / "models_info.json";
  const json document = read_json(info_file);
  if (!document.is_object()) {
    throw_input_error(info_file.string(), "", "an object keyed by obj_id", document.type_name());
  }
  for (const auto& item : document.items()) {
    Source source;
    source.id = parse_int_key(item.key(), info_file.string());
    source.file = dir / model_file_name(*source.id);
    source.id_origin = "models_info.json";
    ModelInfo symmetries;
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

std::vector<Source> collect_sources(const std::vector<std::string>& inputs) {
  std::vector<Source> sources;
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
        if (entry.is_regular_file() && mesh_extensions().count(lower_extension(entry.path()))) {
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
    if (!mesh_extensions().count(lower_extension(path))) {
      throw_input_error("--in " + input, "", "a .ply, .obj, .gltf, .glb or .stl file",
                        "\"" + path.extension().string() + "\"");
    }
    sources.push_back({path, id_from_name(path), "", {}, 0});
  }
  // The same file named twice counts once.
  std::set<fs::path> seen;
  std::vector<Source> unique;
  for (Source& source : sources) {
    std::error_code error;
    fs::path canonical = fs::weakly_canonical(source.file, error);
    if (error) canonical = fs::absolute(source.file);
    if (seen.insert(canonical).second) unique.push_back(std::move(source));
  }
  return unique;
}

void assign_ids(std::vector<Source>& sources) {
  std::map<int, const Source*> taken;
  for (Source& source : sources) {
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
  std::vector<Source*> unnamed;
  for (Source& source : sources) {
    if (!source.id) unnamed.push_back(&source);
  }
  std::stable_sort(unnamed.begin(), unnamed.end(), [](const Source* a, const Source* b) {
    const std::string name_a = a->file.filename().string(), name_b = b->file.filename().string();
    return name_a != name_b ? name_a < name_b : a->file.string() < b->file.string();
  });
  int next = 1;
  for (Source* source : unnamed) {
    while (taken.count(next)) ++next;
    source->obj_id = next;
    source->id_origin = "assigned";
    taken.emplace(next, source);
  }
  std::sort(sources.begin(), sources.end(),
            [](const Source& a, const Source& b) { return a.obj_id < b.obj_id; });
}

// Scales the translations of BOP symmetries (a folder read in other units) to millimetres.
void scale_symmetries(ModelInfo& info, double scale) {
  if (scale == 1.0) return;
  for (json& matrix : info.symmetries_discrete) {
    for (int index : {3, 7, 11}) matrix[index] = matrix[index].get<double>() * scale;
  }
  for (json& symmetry : info.symmetries_continuous) {
    for (json& value : symmetry["offset"]) value = value.get<double>() * scale;
  }
}

std::string symmetry_summary(const ModelInfo& info) {
  if (info.symmetries_discrete.empty() && info.symmetries_continuous.empty()) return "";
  return ", symmetries: " + std::to_string(info.symmetries_discrete.size()) + " discrete, " +
         std::to_string(info.symmetries_continuous.size()) + " continuous";
}

void build_model(const Source& source, LengthUnit unit, double scale, const ModelsOptions& options,
                 const std::map<int, json>& given_symmetries, ObjectModel& model) {
  model.obj_id = source.obj_id;
  model.mesh = import_mesh(source.file, unit);
  model.info = compute_model_info(model.mesh);
  if (source.symmetries) {
    ModelInfo carried = *source.symmetries;
    scale_symmetries(carried, scale);
    model.info.symmetries_discrete = carried.symmetries_discrete;
    model.info.symmetries_continuous = carried.symmetries_continuous;
  }
  if (const auto given = given_symmetries.find(source.obj_id); given != given_symmetries.end()) {
    // Each symmetries_* key the file gives replaces the model's (validated above).
    read_symmetries_json(given->second, options.symmetries, model.info);
  }
  try {
    model.anchors = compute_anchors(model.mesh, options.anchors);
  } catch (const Error& error) {
    throw Error(source.file.string() + ": " + error.what());
  }
}

int run_models(const ModelsOptions& options) {
  const LengthUnit unit = parse_length_unit(options.units, "--units");
  const double scale = unit == LengthUnit::kMetre        ? 1000.0
                       : unit == LengthUnit::kCentimetre ? 10.0
                                                         : 1.0;
  if (options.anchors < 1 || options.anchors > kMaxAnchors) {
    throw_input_error("--anchors", "", "1.." + std::to_string(kMaxAnchors),
                      std::to_string(options.anchors));
  }
  std::vector<Source> sources = collect_sources(options.inputs);
  assign_ids(sources);

  std::map<int, json> given_symmetries;
  if (!options.symmetries.empty()) {
    const std::string name = options.symmetries;
    const json document = read_json(name);
    if (!document.is_object()) {
      throw_input_error(name, "", "an object keyed by obj_id (as models_info.json)",
                        document.type_name());
    }
    std::string known;
    for (const Source& source : sources) {
      known += (known.empty() ? "" : ", ") + std::to_string(source.obj_id);
    }
    for (const auto& item : document.items()) {
      const int id = parse_int_key(item.key(), name);
      const bool present = std::any_of(sources.begin(), sources.end(),
                                       [id](const Source& source) { return source.obj_id == id; });
      if (!present) {
        throw_input_error(name, "key \"" + item.key() + "\"",
                          "the obj_id of an input model (" + known + ")", item.key());
      }
      ModelInfo check;
      read_symmetries_json(item.value(), name + ": \"" + item.key() + "\"", check);
      given_symmetries[id] = item.value();
    }
  }

  for (const Source& source : sources) {
    std::printf("%s -> obj_id %d (%s)\n", source.file.string().c_str(), source.obj_id,
                source.id_origin.c_str());
  }
  std::fflush(stdout);

  std::vector<ObjectModel> models(sources.size());
  std::vector<std::exception_ptr> errors(sources.size());
  tbb::parallel_for(size_t{0}, sources.size(), [&](size_t i) {
    try {
      build_model(sources[i], unit, scale, options, given_symmetries, models[i]);
    } catch (...) {
      errors[i] = std::current_exception();  // reported in id order, whatever the timing
    }
  });
  for (const auto& error : errors) {
    if (error) std::rethrow_exception(error);
  }

  ObjectDb db;
  for (ObjectModel& model : models) db.add(std::move(model));
  db.save(options.out);

  for (size_t i = 0; i < sources.size(); ++i) {
    const ObjectModel& model = db.at(sources[i].obj_id);
    std::printf("obj %6d  %-28s %8zu vertices %8zu faces  diameter %9.3f mm%s%s\n", model.obj_id,
                sources[i].file.filename().string().c_str(), model.mesh.vertices_mm.size(),
                model.mesh.faces.size(), model.info.diameter_mm,
                model.mesh.has_texture() ? ", textured" : "", symmetry_summary(model.info).c_str());
  }
  std::printf("wrote %zu models, models_info.json and anchors.json (K = %d) to %s\n",
              sources.size(), options.anchors, options.out.c_str());
  return rdpn::kExitOk;
}

}  // namespace

Command add_models_command(CLI::App& app) {
  auto options = std::make_shared<ModelsOptions>();
  CLI::App* command = app.add_subcommand(
      "models",
      "Build a BOP models folder (obj_{id:06d}.ply, models_info.json, anchors.json) from CAD "
      "files. Ids come from names obj_000123.*, otherwise 1, 2, 3... in file-name order.");
  command
      ->add_option("--in", options->inputs,
                   "CAD file (.ply .obj .gltf .glb .stl), folder of them, or a BOP models folder "
                   "(its symmetries are kept); repeatable")
      ->required();
  command->add_option("--out", options->out, "output models folder (created)")->required();
  command->add_option("--units", options->units, "length unit of the input files: mm, cm or m")
      ->capture_default_str();
  command->add_option("--anchors", options->anchors, "anchors per object K, 1..256")
      ->capture_default_str();
  command->add_option("--symmetries", options->symmetries,
                      "models_info.json-like file with symmetries_discrete / symmetries_continuous "
                      "for the ids it lists (mm)");
  return [options]() { return run_models(*options); };
}

}  // namespace rdpn::cli
