// rdpn-render models: CAD files (or BOP models folders) -> a BOP models folder with
// models_info.json and anchors.json. The flags and the console report; the builder is
// render/models/model_builder.h.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "render/cli/commands.h"
#include "render/geometry/anchors.h"
#include "render/models/mesh_files.h"
#include "render/models/model_builder.h"
#include "render/models/object_db.h"
#include "render/util/error.h"

namespace rdpn::cli {
namespace {

struct ModelsOptions {
  std::vector<std::string> inputs;
  std::string out;
  std::string units = "mm";
  int anchors = 32;
  std::string symmetries;
};

std::string symmetry_summary(const ModelInfo& info) {
  if (info.symmetries.empty()) return "";
  return ", symmetries: " + std::to_string(info.symmetries.discrete.size()) + " discrete, " +
         std::to_string(info.symmetries.continuous.size()) + " continuous";
}

int run_models(const ModelsOptions& options) {
  ModelBuildOptions build;
  build.inputs = options.inputs;
  build.unit = parse_length_unit(options.units, "--units");
  build.anchors = options.anchors;
  build.symmetries = options.symmetries;
  if (options.anchors < 1 || options.anchors > kMaxAnchors) {
    throw_input_error("--anchors", "", "1.." + std::to_string(kMaxAnchors),
                      std::to_string(options.anchors));
  }
  const ModelBuildPlan plan = plan_model_build(build);
  const std::vector<ModelSource>& sources = plan.sources;

  for (const ModelSource& source : sources) {
    std::printf("%s -> obj_id %d (%s)\n", source.file.string().c_str(), source.obj_id,
                source.id_origin.c_str());
  }
  std::fflush(stdout);

  const ObjectDb db = build_object_db(plan, build);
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
