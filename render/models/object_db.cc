// The object database: BOP models folders, models_info.json and anchors.json.
#include "render/models/object_db.h"

#include <tbb/parallel_for.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <exception>
#include <sstream>

#include "render/models/json_shape.h"
#include "render/models/mesh_files.h"
#include "render/util/atomic_file.h"
#include "render/util/error.h"
#include "render/util/json_io.h"

namespace rdpn {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string quoted(const std::string& text) {
  return "\"" + text + "\"";
}

// An array of exactly n finite numbers, or an error naming `where` and `what`.
void check_numbers(const json& value, size_t n, const std::string& where, const std::string& what) {
  if (!value.is_array() || value.size() != n) {
    throw_input_error(where, "", what, shape_of(value));
  }
  for (size_t i = 0; i < n; ++i) {
    if (!value[i].is_number() || !std::isfinite(value[i].get<double>())) {
      throw_input_error(where + "[" + std::to_string(i) + "]", "", "a finite number",
                        value[i].dump());
    }
  }
}

double finite_number(const json& entry, const std::string& key, const std::string& where) {
  const json& value = require(entry, key, where, "a number");
  if (!value.is_number() || !std::isfinite(value.get<double>())) {
    throw_input_error(where, key, "a finite number", value.dump());
  }
  return value.get<double>();
}

// The JSON number for a float: the shortest decimal that reads back to the same float.
json float_number(float value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  double shortest = static_cast<double>(value);
  if (result.ec == std::errc()) {
    double parsed = 0;
    const auto back = std::from_chars(buffer, result.ptr, parsed);
    if (back.ec == std::errc() && static_cast<float>(parsed) == value) shortest = parsed;
  }
  return shortest;
}

std::string extension_for_image_bytes(const std::string& bytes) {
  if (bytes.size() >= 8 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0) return ".png";
  if (bytes.size() >= 3 && static_cast<unsigned char>(bytes[0]) == 0xFF &&
      static_cast<unsigned char>(bytes[1]) == 0xD8) {
    return ".jpg";
  }
  return ".png";
}

}  // namespace

std::string model_file_name(int obj_id) {
  char name[32];
  std::snprintf(name, sizeof(name), "obj_%06d.ply", obj_id);
  return name;
}

// ---------------------------------------------------------------------------------------------
// models_info.json

json model_info_to_json(const ModelInfo& info) {
  json entry = json::object();
  entry["diameter"] = info.diameter_mm;
  entry["min_x"] = info.min_mm.x();
  entry["min_y"] = info.min_mm.y();
  entry["min_z"] = info.min_mm.z();
  entry["size_x"] = info.size_mm.x();
  entry["size_y"] = info.size_mm.y();
  entry["size_z"] = info.size_mm.z();
  write_symmetries_json(info.symmetries, entry);
  return entry;
}

ModelInfo model_info_from_json(const json& entry, const std::string& where) {
  if (!entry.is_object()) {
    throw_input_error(where, "", "an object with diameter, min_x.., size_x..", shape_of(entry));
  }
  ModelInfo info;
  info.diameter_mm = finite_number(entry, "diameter", where);
  if (info.diameter_mm < 0) {
    throw_input_error(where, "diameter", "a non-negative number", entry["diameter"].dump());
  }
  const char* axes[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    info.min_mm[k] = finite_number(entry, std::string("min_") + axes[k], where);
    info.size_mm[k] = finite_number(entry, std::string("size_") + axes[k], where);
    if (info.size_mm[k] < 0) {
      throw_input_error(where, std::string("size_") + axes[k], "a non-negative number",
                        entry[std::string("size_") + axes[k]].dump());
    }
  }
  read_symmetries_json(entry, where, info.symmetries);
  return info;
}

// ---------------------------------------------------------------------------------------------
// anchors.json

std::map<int, std::vector<Eigen::Vector3f>> read_anchors_json(const fs::path& file) {
  const std::string name = file.string();
  const json document = read_json(file);
  if (!document.is_object()) {
    throw_input_error(name, "", "an object {\"<obj_id>\": [[x, y, z], ...]}", shape_of(document));
  }
  std::map<int, std::vector<Eigen::Vector3f>> anchors;
  for (const auto& item : document.items()) {
    const int obj_id = parse_int_key(item.key(), name);
    const std::string where = name + ": " + quoted(item.key());
    const json& list = item.value();
    if (!list.is_array() || list.empty() || list.size() > static_cast<size_t>(kMaxAnchors)) {
      throw_input_error(where, "",
                        "a list of 1.." + std::to_string(kMaxAnchors) + " anchors [x, y, z] (mm)",
                        shape_of(list));
    }
    std::vector<Eigen::Vector3f> points;
    points.reserve(list.size());
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string element = where + "[" + std::to_string(i) + "]";
      check_numbers(list[i], 3, element, "3 numbers [x, y, z] (mm)");
      points.emplace_back(list[i][0].get<float>(), list[i][1].get<float>(),
                          list[i][2].get<float>());
      if (!points.back().allFinite()) {
        throw_input_error(element, "", "coordinates finite in float", list[i].dump());
      }
    }
    anchors[obj_id] = std::move(points);
  }
  return anchors;
}

void write_anchors_json(const fs::path& file,
                        const std::map<int, std::vector<Eigen::Vector3f>>& anchors) {
  json document = json::object();
  for (const auto& [obj_id, points] : anchors) {
    json list = json::array();
    for (const auto& p : points) {
      list.push_back(json::array({float_number(p.x()), float_number(p.y()), float_number(p.z())}));
    }
    document[std::to_string(obj_id)] = std::move(list);
  }
  write_json(file, document);
}

// ---------------------------------------------------------------------------------------------
// ObjectDb

AnchorSet compute_anchors(const TriangleMesh& mesh, int k) {
  RDPN_CHECK(!mesh.vertices_mm.empty()) << "compute_anchors on a mesh without vertices";
  Eigen::Vector3f lo = mesh.vertices_mm.front();
  Eigen::Vector3f hi = lo;
  for (const auto& v : mesh.vertices_mm) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  // The same centre as ModelInfo::bbox_centre_mm() of compute_model_info(mesh).
  const Eigen::Vector3d min = lo.cast<double>();
  const Eigen::Vector3d centre = min + 0.5 * (hi.cast<double>() - min);
  return AnchorSet(farthest_point_anchors(mesh.vertices_mm, centre.cast<float>(), k));
}

namespace {

void load_model(const fs::path& models_dir, bool have_anchors,
                const std::map<int, std::vector<Eigen::Vector3f>>& stored_anchors, int default_k,
                ObjectModel& model) {
  const fs::path ply = models_dir / model_file_name(model.obj_id);
  model.mesh = import_mesh(ply);

  if (have_anchors) {
    model.anchors = AnchorSet(stored_anchors.at(model.obj_id));
    return;
  }
  try {
    model.anchors = compute_anchors(model.mesh, default_k);
  } catch (const Error& error) {
    throw Error(ply.string() + ": " + error.what());
  }
}

}  // namespace

ObjectDb ObjectDb::load(const fs::path& models_dir, int default_k) {
  const std::string dir_name = models_dir.string();
  if (!fs::is_directory(models_dir)) {
    throw_input_error(dir_name, "", "a BOP models folder",
                      fs::exists(models_dir) ? "not a folder" : "no such folder");
  }
  const fs::path info_file = models_dir / "models_info.json";
  const std::string info_name = info_file.string();
  if (!fs::exists(info_file)) {
    throw_input_error(info_name, "", "a models_info.json in the models folder", "no such file");
  }
  const json document = read_json(info_file);
  if (!document.is_object() || document.empty()) {
    throw_input_error(info_name, "", "an object {\"<obj_id>\": {\"diameter\": ..., ...}, ...}",
                      shape_of(document));
  }
  std::vector<ObjectModel> models;
  for (const auto& item : document.items()) {
    ObjectModel model;
    model.obj_id = parse_int_key(item.key(), info_name);
    model.info = model_info_from_json(item.value(), info_name + ": " + quoted(item.key()));
    models.push_back(std::move(model));
  }

  const fs::path anchors_file = models_dir / "anchors.json";
  const bool have_anchors = fs::exists(anchors_file);
  std::map<int, std::vector<Eigen::Vector3f>> stored_anchors;
  if (have_anchors) {
    stored_anchors = read_anchors_json(anchors_file);
    for (const ObjectModel& model : models) {
      if (!stored_anchors.count(model.obj_id)) {
        throw_input_error(anchors_file.string(), quoted(std::to_string(model.obj_id)),
                          "anchors for every object of models_info.json", "missing");
      }
    }
  }
  if (!have_anchors && (default_k < 1 || default_k > kMaxAnchors)) {
    throw_input_error(dir_name, "anchors K", "1.." + std::to_string(kMaxAnchors),
                      std::to_string(default_k));
  }

  for (const ObjectModel& model : models) {
    const fs::path ply = models_dir / model_file_name(model.obj_id);
    if (!fs::exists(ply)) {
      throw_input_error(
          ply.string(), "",
          "the model file of obj_id " + std::to_string(model.obj_id) + " (models_info.json)",
          "no such file");
    }
  }

  // Parallel over objects; the error reported is that of the first failing object in file order,
  // whatever the thread timing.
  std::vector<std::exception_ptr> errors(models.size());
  tbb::parallel_for(size_t{0}, models.size(), [&](size_t i) {
    try {
      load_model(models_dir, have_anchors, stored_anchors, default_k, models[i]);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  });
  for (const auto& error : errors) {
    if (error) std::rethrow_exception(error);
  }

  ObjectDb db;
  for (ObjectModel& model : models) db.objects_[model.obj_id] = std::move(model);
  if (have_anchors) db.anchors_file_ = anchors_file;
  return db;
}

void require_anchor_count(const ObjectDb& db, int k, const std::string& setting) {
  if (db.anchors_file().empty()) return;
  for (const auto& [obj_id, model] : db.objects()) {
    if (static_cast<int>(model.anchors.size()) == k) continue;
    throw_input_error(setting, "",
                      "the K of " + db.anchors_file().string() + ", " +
                          std::to_string(model.anchors.size()) + " (obj_id " +
                          std::to_string(obj_id) +
                          "; for another K build a models folder with `rdpn-render models "
                          "--anchors K`)",
                      std::to_string(k));
  }
}

const ObjectModel& ObjectDb::at(int obj_id) const {
  const auto found = objects_.find(obj_id);
  if (found == objects_.end()) {
    std::string known;
    for (const auto& [id, model] : objects_)
      known += (known.empty() ? "" : ", ") + std::to_string(id);
    throw_input_error("object database", "obj_id",
                      known.empty() ? "an object (the database is empty)" : "one of " + known,
                      std::to_string(obj_id));
  }
  return found->second;
}

std::vector<int> ObjectDb::ids() const {
  std::vector<int> ids;
  ids.reserve(objects_.size());
  for (const auto& [id, model] : objects_) ids.push_back(id);
  return ids;
}

void ObjectDb::add(ObjectModel model) {
  RDPN_CHECK(model.obj_id >= 0) << "obj_id " << model.obj_id;
  const int id = model.obj_id;
  objects_[id] = std::move(model);
}

void ObjectDb::save(const fs::path& models_dir) const {
  for (const auto& [obj_id, model] : objects_) {  // check everything before writing anything
    if (model.anchors.size() == 0) {
      throw_input_error((models_dir / model_file_name(obj_id)).string(), "anchors",
                        "1.." + std::to_string(kMaxAnchors) + " anchors",
                        "none (compute them with farthest_point_anchors)");
    }
  }
  ensure_writable_directory(models_dir);
  const fs::path folder = fs::absolute(models_dir).lexically_normal();
  json info_document = json::object();
  std::map<int, std::vector<Eigen::Vector3f>> anchors;
  for (const auto& [obj_id, model] : objects_) {
    const fs::path ply = models_dir / model_file_name(obj_id);
    const std::string stem = ply.stem().string();
    const TriangleMesh* mesh = &model.mesh;
    TriangleMesh relocated;
    if (!model.mesh.embedded_texture.empty()) {
      relocated = model.mesh;
      relocated.texture = folder / (stem + extension_for_image_bytes(model.mesh.embedded_texture));
      relocated.embedded_texture.clear();
      write_file_atomic(relocated.texture, model.mesh.embedded_texture);
      mesh = &relocated;
    } else if (!model.mesh.texture.empty() &&
               fs::absolute(model.mesh.texture).lexically_normal().parent_path() != folder) {
      relocated = model.mesh;
      relocated.texture = folder / (stem + model.mesh.texture.extension().string());
      write_file_atomic(relocated.texture, read_file(model.mesh.texture));
      mesh = &relocated;
    }
    write_ply(ply, *mesh);
    info_document[std::to_string(obj_id)] = model_info_to_json(model.info);
    anchors[obj_id] = model.anchors.anchors_mm();
  }
  write_anchors_json(models_dir / "anchors.json", anchors);
  write_json(models_dir / "models_info.json", info_document);
}

InstanceAnchors instance_anchors(const ObjectDb& db, const std::vector<GtInstance>& gt) {
  return [&db, &gt](uint32_t instance) -> const AnchorSet* {
    if (instance == 0 || instance > gt.size()) return nullptr;
    const auto found = db.objects().find(gt[instance - 1].obj_id);
    return found == db.objects().end() ? nullptr : &found->second.anchors;
  };
}

}  // namespace rdpn
