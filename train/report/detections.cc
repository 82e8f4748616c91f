#include "train/report/detections.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>

#include "render/util/error.h"
#include "render/util/json_io.h"

namespace rdpn::report {
namespace {
using nlohmann::json;

const json& member(const json& element, const char* key, const std::string& where,
                   const std::string& what) {
  return require(element, key, where, what);
}

int read_id(const json& element, const char* key, const std::string& where) {
  const json& value = member(element, key, where, "a non-negative integer");
  if (!value.is_number_integer() || value.get<long long>() < 0 ||
      value.get<long long>() > 1000000000) {
    throw_input_error(where, key, "a non-negative integer", value.dump());
  }
  return value.get<int>();
}

double read_finite(const json& value, const std::string& where, const std::string& key) {
  if (!value.is_number() || !std::isfinite(value.get<double>())) {
    throw_input_error(where, key, "a finite number", value.dump());
  }
  return value.get<double>();
}

}  // namespace

std::vector<Detection> read_detections(const std::filesystem::path& file) {
  const json root = read_json(file);
  if (!root.is_array()) {
    throw_input_error(file.string(), "", "a list of detections", root.type_name());
  }
  std::vector<Detection> detections;
  detections.reserve(root.size());
  for (size_t i = 0; i < root.size(); ++i) {
    const json& element = root[i];
    const std::string where = file.string() + ": [" + std::to_string(i) + "]";
    if (!element.is_object()) throw_input_error(where, "", "an object", element.type_name());
    Detection d;
    d.scene_id = read_id(element, "scene_id", where);
    d.im_id = read_id(element, "image_id", where);
    d.obj_id = read_id(element, "category_id", where);
    const json& bbox = member(element, "bbox", where, "[x, y, w, h]");
    if (!bbox.is_array() || bbox.size() != 4) {
      throw_input_error(where, "bbox", "[x, y, w, h] (4 numbers)", bbox.dump());
    }
    for (int j = 0; j < 4; ++j) {
      d.bbox_xywh[j] = read_finite(bbox[j], where, "bbox[" + std::to_string(j) + "]");
    }
    if (d.bbox_xywh[2] < 0 || d.bbox_xywh[3] < 0) {
      throw_input_error(where, "bbox", "w >= 0 and h >= 0", bbox.dump());
    }
    d.score = read_finite(member(element, "score", where, "a number"), where, "score");
    if (const auto time = element.find("time"); time != element.end()) {
      d.time_s = read_finite(*time, where, "time");
    }
    detections.push_back(d);
  }
  return detections;
}

std::vector<Detection> select_detections(std::vector<Detection> detections, bool top1) {
  std::stable_sort(detections.begin(), detections.end(),
                   [](const Detection& a, const Detection& b) {
                     return std::make_tuple(a.scene_id, a.im_id, a.obj_id, -a.score) <
                            std::make_tuple(b.scene_id, b.im_id, b.obj_id, -b.score);
                   });
  if (!top1) return detections;
  std::vector<Detection> kept;
  for (const Detection& d : detections) {
    if (kept.empty() || kept.back().scene_id != d.scene_id || kept.back().im_id != d.im_id ||
        kept.back().obj_id != d.obj_id) {
      kept.push_back(d);
    }
  }
  return kept;
}

}  // namespace rdpn::report
