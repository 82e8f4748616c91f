#pragma once
// Pictures of pose estimates: outlines of models at poses drawn over an image, and sheets of such
// pictures. Silhouettes come from the exact label renderer (one ray per pixel centre), so an
// outline follows the pixels that the model covers at that pose.
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "render/geometry/camera.h"
#include "render/geometry/pose.h"
#include "render/raycast/label_renderer.h"

namespace rdpn::report {

/// Silhouette of model `obj_id` of renderer.db() at `cam_from_obj`, rendered alone (no amodal
/// pass): CV_8U, k.height x k.width, 1 where the ray through the pixel centre hits the model, 0
/// elsewhere. Only the pixels within the projection of the model's bounding box (ModelInfo) are
/// traced. Throws rdpn::Error for an obj_id that is not in the database or an empty image size.
cv::Mat render_silhouette(const LabelRenderer& renderer, int obj_id, const Pose& cam_from_obj,
                          const Intrinsics& k);

struct OutlinePose {
  int obj_id = 0;
  Pose cam_from_obj;
  cv::Scalar colour_bgr;
};

/// A copy of `bgr` (CV_8UC3, or CV_8UC1 converted to BGR; k.width x k.height) with the outline of
/// each pose drawn in its colour, in the given order (later ones on top): every contour (outer
/// and holes) of render_silhouette, `thickness` px wide, no anti-aliasing, so every changed pixel
/// has exactly that colour and lies within `thickness` px of the silhouette's boundary pixels. A
/// pose whose silhouette is empty draws nothing. Throws rdpn::Error for another image type or size,
/// thickness < 1 or an unknown obj_id.
cv::Mat draw_outlines(const cv::Mat& bgr, const LabelRenderer& renderer, const Intrinsics& k,
                      const std::vector<OutlinePose>& poses, int thickness = 2);

struct PredictionOverlayOptions {
  int thickness = 2;        // outline width, px
  bool draw_ids = true;     // "obj N" above each outline
  bool draw_boxes = false;  // 1 px rectangle around each silhouette (in its outline's colour)
};

/// kPredictedColour (green) outlines of `predicted` over kTrueColour (blue) outlines of `truth`
/// (their colour_bgr is ignored), with the options above: ids are written above every predicted
/// outline and above true outlines whose obj_id has no prediction. Errors as draw_outlines.
cv::Mat draw_prediction_overlay(const cv::Mat& bgr, const LabelRenderer& renderer,
                                const Intrinsics& k, const std::vector<OutlinePose>& predicted,
                                const std::vector<OutlinePose>& truth,
                                const PredictionOverlayOptions& options = {});

inline const cv::Scalar kPredictedColour{0, 255, 0};  // BGR green
inline const cv::Scalar kTrueColour{255, 0, 0};       // BGR blue

/// The tiles (CV_8UC3 or CV_8UC1, any sizes) in a grid of `cols` columns, row-major, each scaled
/// to tile_width keeping its aspect ratio and placed top-left in a cell as tall as the tallest
/// scaled tile (dark grey around); captions[i] (white on a black outline) at the top-left of tile
/// i. `captions` has one entry per tile or is empty. The sheet is min(cols, n) * tile_width wide.
/// Throws rdpn::Error for no tiles, an empty or other-typed tile, a caption count that does not
/// match, cols < 1 or tile_width < 16.
cv::Mat make_overlay_sheet(const std::vector<cv::Mat>& tiles,
                           const std::vector<std::string>& captions, int cols = 4,
                           int tile_width = 320);

/// make_overlay_sheet written atomically to `file` (JPEG or PNG by extension).
void write_overlay_sheet(const std::filesystem::path& file, const std::vector<cv::Mat>& tiles,
                         const std::vector<std::string>& captions, int cols = 4,
                         int tile_width = 320);

}  // namespace rdpn::report
