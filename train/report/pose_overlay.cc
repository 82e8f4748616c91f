#include "train/report/pose_overlay.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <set>

#include "render/io/image_io.h"
#include "render/util/error.h"

namespace rdpn::report {
namespace {

std::string describe(const cv::Mat& image) {
  return std::to_string(image.cols) + " x " + std::to_string(image.rows) + ", " +
         std::to_string(image.channels()) + " channel(s), depth " + std::to_string(image.depth());
}

/// A BGR copy of `bgr` after checking it against k.
cv::Mat checked_copy(const cv::Mat& bgr, const Intrinsics& k) {
  if (bgr.depth() != CV_8U || (bgr.channels() != 3 && bgr.channels() != 1) || bgr.cols != k.width ||
      bgr.rows != k.height) {
    throw_input_error("pose overlay", "image",
                      "8-bit BGR (or grey) of the camera's size " + std::to_string(k.width) +
                          " x " + std::to_string(k.height),
                      describe(bgr));
  }
  cv::Mat out;
  if (bgr.channels() == 1) {
    cv::cvtColor(bgr, out, cv::COLOR_GRAY2BGR);
  } else {
    out = bgr.clone();
  }
  return out;
}

void check_thickness(int thickness) {
  if (thickness < 1) {
    throw_input_error("pose overlay", "thickness", ">= 1 px", std::to_string(thickness));
  }
}

/// Draws the contours of `mask` (CV_8U 0/1) in `colour`; returns the mask's bounding box (empty
/// when the mask is).
cv::Rect draw_mask_outline(cv::Mat& image, const cv::Mat& mask, const cv::Scalar& colour,
                           int thickness) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
  if (contours.empty()) return {};
  cv::drawContours(image, contours, -1, colour, thickness, cv::LINE_8);
  return cv::boundingRect(mask);
}

void put_label(cv::Mat& image, const std::string& text, const cv::Rect& box,
               const cv::Scalar& colour) {
  const cv::Point origin(std::clamp(box.x, 2, std::max(2, image.cols - 40)),
                         std::clamp(box.y - 6, 12, std::max(12, image.rows - 4)));
  cv::putText(image, text, origin, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 3,
              cv::LINE_AA);
  cv::putText(image, text, origin, cv::FONT_HERSHEY_SIMPLEX, 0.45, colour, 1, cv::LINE_AA);
}

}  // namespace

cv::Mat render_silhouette(const LabelRenderer& renderer, int obj_id, const Pose& cam_from_obj,
                          const Intrinsics& k) {
  if (k.width <= 0 || k.height <= 0) {
    throw_input_error("pose overlay", "camera width, height", "a positive image size",
                      std::to_string(k.width) + " x " + std::to_string(k.height));
  }
  const ObjectModel& model = renderer.db().at(obj_id);  // throws for an unknown id
  cv::Mat mask(k.height, k.width, CV_8U, cv::Scalar(0));
  // Only pixel centres inside the projected bounding box can see the model: trace a camera
  // cropped to it (same rays: the principal point shifts with the crop).
  const PixelRect rect = projected_box(k, model.info, cam_from_obj, {0, 0, k.width, k.height});
  if (rect.empty()) return mask;
  const Intrinsics crop = window_camera(k, rect);
  GtInstance instance;
  instance.obj_id = obj_id;
  instance.cam_from_obj = cam_from_obj;
  LabelPassOptions options;
  options.amodal = false;
  const RenderedFrame frame = renderer.render(crop, {instance}, options);
  for (int v = 0; v < crop.height; ++v) {
    uint8_t* row = mask.ptr<uint8_t>(rect.v0 + v) + rect.u0;
    for (int u = 0; u < crop.width; ++u) {
      row[u] = frame.labels.instance[static_cast<size_t>(v) * crop.width + u] == 1 ? 1 : 0;
    }
  }
  return mask;
}

cv::Mat draw_outlines(const cv::Mat& bgr, const LabelRenderer& renderer, const Intrinsics& k,
                      const std::vector<OutlinePose>& poses, int thickness) {
  check_thickness(thickness);
  cv::Mat out = checked_copy(bgr, k);
  for (const OutlinePose& pose : poses) {
    draw_mask_outline(out, render_silhouette(renderer, pose.obj_id, pose.cam_from_obj, k),
                      pose.colour_bgr, thickness);
  }
  return out;
}

cv::Mat draw_prediction_overlay(const cv::Mat& bgr, const LabelRenderer& renderer,
                                const Intrinsics& k, const std::vector<OutlinePose>& predicted,
                                const std::vector<OutlinePose>& truth,
                                const PredictionOverlayOptions& options) {
  check_thickness(options.thickness);
  cv::Mat out = checked_copy(bgr, k);
  struct Label {
    std::string text;
    cv::Rect box;
    cv::Scalar colour;
  };
  std::vector<Label> labels;
  std::set<int> predicted_ids;
  for (const OutlinePose& pose : predicted) predicted_ids.insert(pose.obj_id);
  const auto draw = [&](const std::vector<OutlinePose>& poses, const cv::Scalar& colour,
                        bool is_truth) {
    for (const OutlinePose& pose : poses) {
      const cv::Mat mask = render_silhouette(renderer, pose.obj_id, pose.cam_from_obj, k);
      const cv::Rect box = draw_mask_outline(out, mask, colour, options.thickness);
      if (box.empty()) continue;
      if (options.draw_boxes) cv::rectangle(out, box, colour, 1, cv::LINE_8);
      if (options.draw_ids && (!is_truth || predicted_ids.count(pose.obj_id) == 0)) {
        labels.push_back({"obj " + std::to_string(pose.obj_id), box, colour});
      }
    }
  };
  draw(truth, kTrueColour, true);
  draw(predicted, kPredictedColour, false);
  // Text last, so that no outline covers it.
  for (const Label& label : labels) put_label(out, label.text, label.box, label.colour);
  return out;
}

cv::Mat make_overlay_sheet(const std::vector<cv::Mat>& tiles,
                           const std::vector<std::string>& captions, int cols, int tile_width) {
  if (tiles.empty()) throw_input_error("overlay sheet", "tiles", "at least one tile", "none");
  if (cols < 1 || tile_width < 16) {
    throw_input_error("overlay sheet", "cols, tile width", ">= 1, >= 16 px",
                      std::to_string(cols) + ", " + std::to_string(tile_width));
  }
  if (!captions.empty() && captions.size() != tiles.size()) {
    throw_input_error("overlay sheet", "captions",
                      "one per tile (" + std::to_string(tiles.size()) + ") or none",
                      std::to_string(captions.size()));
  }
  std::vector<cv::Mat> scaled;
  int cell_height = 1;
  for (size_t i = 0; i < tiles.size(); ++i) {
    const cv::Mat& tile = tiles[i];
    if (tile.empty() || tile.depth() != CV_8U || (tile.channels() != 3 && tile.channels() != 1)) {
      throw_input_error("overlay sheet", "tile " + std::to_string(i), "a non-empty 8-bit BGR image",
                        describe(tile));
    }
    cv::Mat bgr;
    if (tile.channels() == 1) {
      cv::cvtColor(tile, bgr, cv::COLOR_GRAY2BGR);
    } else {
      bgr = tile;
    }
    const int height =
        std::max(1, static_cast<int>(std::lround(bgr.rows * double(tile_width) / bgr.cols)));
    cv::Mat resized;
    cv::resize(bgr, resized, cv::Size(tile_width, height), 0, 0,
               tile_width < bgr.cols ? cv::INTER_AREA : cv::INTER_LINEAR);
    cell_height = std::max(cell_height, height);
    scaled.push_back(resized);
  }
  const int n = static_cast<int>(scaled.size());
  const int columns = std::min(cols, n);
  const int rows = (n + columns - 1) / columns;
  cv::Mat sheet(rows * cell_height, columns * tile_width, CV_8UC3, cv::Scalar(40, 40, 40));
  for (int i = 0; i < n; ++i) {
    cv::Mat cell = sheet(cv::Rect((i % columns) * tile_width, (i / columns) * cell_height,
                                  tile_width, scaled[i].rows));
    scaled[i].copyTo(cell);
    if (!captions.empty() && !captions[i].empty()) {
      const cv::Point origin(4, 14);
      cv::putText(cell, captions[i], origin, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 3,
                  cv::LINE_AA);
      cv::putText(cell, captions[i], origin, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                  cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    }
  }
  return sheet;
}

void write_overlay_sheet(const std::filesystem::path& file, const std::vector<cv::Mat>& tiles,
                         const std::vector<std::string>& captions, int cols, int tile_width) {
  write_image(file, make_overlay_sheet(tiles, captions, cols, tile_width));
}

}  // namespace rdpn::report
