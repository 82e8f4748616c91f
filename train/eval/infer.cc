#include "train/eval/infer.h"

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "render/io/bop_io.h"
#include "render/raycast/label_renderer.h"
#include "render/util/atomic_file.h"
#include "render/util/error.h"
#include "train/data/rgbd_io.h"
#include "train/estimate/network_estimator.h"
#include "train/report/pose_overlay.h"

namespace rdpn::train {
namespace fs = std::filesystem;

namespace {

std::string list_of(const std::vector<int>& ids) {
  std::string text;
  for (const int id : ids) text += (text.empty() ? "" : ", ") + std::to_string(id);
  return text;
}

double number_at(const nlohmann::json& entry, const char* key, const std::string& where) {
  if (!entry.contains(key) || !entry[key].is_number())
    throw_input_error(where, key, "a number", entry.contains(key) ? entry[key].dump() : "missing");
  return entry[key].get<double>();
}

}  // namespace

std::vector<PoseRequest> read_boxes(const fs::path& file, int width, int height,
                                    const std::vector<int>& known) {
  std::ifstream in(file);
  if (!in) throw_input_error(file.string(), "", "a JSON list of boxes", "no such file");
  nlohmann::json doc;
  try {
    in >> doc;
  } catch (const nlohmann::json::exception& e) {
    throw_input_error(file.string(), "", "JSON", e.what());
  }
  if (!doc.is_array()) throw_input_error(file.string(), "", "a JSON list", doc.type_name());
  std::vector<PoseRequest> requests;
  for (size_t i = 0; i < doc.size(); ++i) {
    const nlohmann::json& entry = doc[i];
    const std::string where = file.string() + ": entry " + std::to_string(i);
    const char* id_key = entry.contains("obj_id") ? "obj_id" : "category_id";
    PoseRequest r;
    // An integer id: 4.7 is no id, and 1e20 would not fit an int (no silent conversion).
    const nlohmann::json* id = entry.contains(id_key) ? &entry[id_key] : nullptr;
    if (!id || !id->is_number_integer() || id->get<long long>() < 1 ||
        id->get<long long>() > 999999) {
      throw_input_error(where, id_key, "an object id (an integer in [1, 999999])",
                        id ? id->dump() : "missing");
    }
    r.obj_id = id->get<int>();
    if (!std::count(known.begin(), known.end(), r.obj_id))
      throw_input_error(where, id_key, "one of the trained objects (" + list_of(known) + ")",
                        std::to_string(r.obj_id));
    if (!entry.contains("bbox") || !entry["bbox"].is_array() || entry["bbox"].size() != 4)
      throw_input_error(where, "bbox", "[x, y, w, h]",
                        entry.contains("bbox") ? entry["bbox"].dump() : "missing");
    for (int c = 0; c < 4; ++c) {
      if (!entry["bbox"][c].is_number())
        throw_input_error(where, "bbox", "four numbers", entry["bbox"].dump());
      r.bbox_xywh[c] = entry["bbox"][c].get<double>();
    }
    const auto& b = r.bbox_xywh;
    if (b[2] <= 0 || b[3] <= 0 || b[0] + b[2] < 0 || b[1] + b[3] < 0 || b[0] > width - 1 ||
        b[1] > height - 1)
      throw_input_error(where, "bbox",
                        "w, h > 0 and a box that overlaps the " + std::to_string(width) + " x " +
                            std::to_string(height) + " image",
                        entry["bbox"].dump());
    if (entry.contains("score")) r.score = number_at(entry, "score", where);
    requests.push_back(r);
  }
  return requests;
}

std::vector<PoseResult> infer(NetworkEstimator& estimator, const InferOptions& options) {
  ImageCamera camera = read_camera_json(options.camera);
  if (options.depth_scale > 0) camera.depth_scale = options.depth_scale;
  const RgbdImage image =
      read_rgbd(options.rgb, options.depth, camera.intrinsics, camera.depth_scale);
  check_depth_is_mm(image.depth_mm, options.depth, camera.depth_scale);
  const std::vector<PoseRequest> requests =
      read_boxes(options.boxes, image.k.width, image.k.height, estimator.obj_ids());
  const std::vector<PoseResult> results = estimator.estimate(image, requests);

  ensure_writable_directory(options.out);
  nlohmann::json poses = nlohmann::json::array();
  std::vector<report::OutlinePose> outlines;
  for (size_t i = 0; i < results.size(); ++i) {
    const PoseResult& r = results[i];
    std::vector<double> rotation, translation;
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) rotation.push_back(r.cam_from_obj.R(a, b));
      translation.push_back(r.cam_from_obj.t_mm[a]);
    }
    poses.push_back({{"obj_id", r.obj_id},
                     {"score", r.score},
                     {"bbox", requests[i].bbox_xywh},
                     {"R", rotation},
                     {"t", translation},
                     {"time_s", r.time_s}});
    outlines.push_back({r.obj_id, r.cam_from_obj, cv::Scalar(0, 220, 0)});
  }
  write_file_atomic(options.out / "poses.json", poses.dump(2) + "\n");
  const LabelRenderer renderer(estimator.db());
  cv::Mat overlay = report::draw_outlines(image.bgr, renderer, image.k, outlines);
  for (size_t i = 0; i < requests.size(); ++i) {
    const auto& b = requests[i].bbox_xywh;
    cv::rectangle(overlay, cv::Rect2d(b[0], b[1], b[2], b[3]), cv::Scalar(0, 200, 255), 1);
    cv::putText(overlay, std::to_string(requests[i].obj_id), cv::Point2d(b[0], b[1] - 3),
                cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 200, 255), 1);
  }
  std::vector<uchar> png;
  cv::imencode(".png", overlay, png);
  write_file_atomic(options.out / "overlay.png", std::string(png.begin(), png.end()));
  return results;
}

}  // namespace rdpn::train
