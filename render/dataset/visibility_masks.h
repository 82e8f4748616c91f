#pragma once
// The visibility rules applied to a rendered frame (the labels job's "Visibility", see
// dataset_labels.h): visible masks by bop_toolkit's bop19 rule or by the instance-id partition
// of the label pass, and the scene_gt_info entries they give. Masks are CV_8U images of the
// frame's size, 255 = visible, one per GT instance in scene_gt order; depths in mm, row-major.
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "render/geometry/camera.h"
#include "render/geometry/pixel_convention.h"
#include "render/io/bop_io.h"
#include "render/io/label_file.h"
#include "render/raycast/label_renderer.h"
#include "render/raycast/ray_caster.h"

namespace rdpn {

/// bop_toolkit's delta of the bop19 rule (calc_gt_info.py, calc_gt_masks.py), mm.
constexpr double kBop19DeltaMm = 15.0;

/// Visible masks (CV_8U, 255 = visible) by bop_toolkit's bop19 rule (see above) for a frame that
/// `renderer` rendered with amodal silhouettes through sampling_camera(camera, convention)
/// (pixel_convention.h): d_model is the depth of each instance alone (the frame's own depth where
/// the instance is the visible one, a trace of the instance alone where another hides it),
/// `measured_mm` the measured depth (0 = none; its pixels are the depth PNG's), delta in mm.
/// Distances along the pixel rays use `camera` (the BOP file's cam_K), as bop_toolkit does.
std::vector<cv::Mat> bop19_visible_masks(const LabelRenderer& renderer, const Intrinsics& camera,
                                         const std::vector<GtInstance>& instances,
                                         const RenderedFrame& frame,
                                         const std::vector<float>& measured_mm, double delta_mm,
                                         PixelConvention convention = PixelConvention::kOpenCv);
/// The same into `masks` (one per instance; masks of the right size are reused as zero_image
/// of image_io.h does).
void bop19_visible_masks(const LabelRenderer& renderer, const Intrinsics& camera,
                         const std::vector<GtInstance>& instances, const RenderedFrame& frame,
                         const std::vector<float>& measured_mm, double delta_mm,
                         std::vector<cv::Mat>& masks,
                         PixelConvention convention = PixelConvention::kOpenCv);

/// scene_gt_info entries of a frame from its amodal silhouettes, `visible` masks and the depth
/// that decides px_count_valid (> 0); equal to compute_gt_info (gt_info.h) for the partition
/// masks and the same depth, in one pass over each instance's box.
std::vector<GtInfo> frame_gt_info(const RenderedFrame& frame, const std::vector<cv::Mat>& visible,
                                  const std::vector<float>& valid_depth_mm);
/// The same from the amodal silhouettes of a frame of width x height.
std::vector<GtInfo> frame_gt_info(const std::vector<AmodalSilhouette>& amodal, int width,
                                  int height, const std::vector<cv::Mat>& visible,
                                  const std::vector<float>& valid_depth_mm);

/// The instance-id partition masks (visible_masks of gt_info.h), one pass over the image.
std::vector<cv::Mat> partition_masks(const LabelImage& labels, int instance_count);
/// The same into `masks` (instance_count of them; masks of the right size are reused).
void partition_masks(const LabelImage& labels, int instance_count, std::vector<cv::Mat>& masks);

/// The union of the amodal silhouettes of a width x height frame into `region`: one byte per
/// pixel, row-major, 1 inside some instance's silhouette, 0 elsewhere (version 3's depth region
/// of label_file.h). `region` is resized and rewritten; only the silhouettes' boxes are read.
void silhouette_union(const std::vector<AmodalSilhouette>& amodal, int width, int height,
                      std::vector<uint8_t>& region);

// --- the working-memory variants of the labels job (DatasetLabeler) ---------------------------

/// The part of an amodal silhouette's canvas box that lies inside the image.
PixelRect in_image_box(const AmodalSilhouette& amodal, int width, int height);

/// `rect` as a cv::Rect (empty stays empty).
cv::Rect to_cv_rect(const PixelRect& rect);

/// Makes `masks` `count` zero CV_8U images of rows x cols: pixels held by one cv::Mat alone and
/// of that size are reused, and then only their `boxes` (where they may be non-zero; one per
/// mask, or none: anywhere) are cleared.
void clear_masks(std::vector<cv::Mat>& masks, const std::vector<cv::Rect>& boxes, size_t count,
                 int rows, int cols);

/// partition_masks into `masks`: instance_count zero images of the labels' size; only the
/// pixels inside `extent` (when known) are read.
void partition_into_zeros(const LabelImage& labels, const LabelExtent& extent, int instance_count,
                          std::vector<cv::Mat>& masks);

/// bop19_visible_masks into `masks`: one zero image of the labels' size per instance; only the
/// pixels inside each instance's silhouette box in the image are written.
void bop19_into_zeros(const LabelRenderer& renderer, const Intrinsics& camera,
                      const std::vector<GtInstance>& instances, const RenderedFrame& frame,
                      const std::vector<float>& measured_mm, double delta_mm,
                      std::vector<cv::Mat>& masks,
                      PixelConvention convention = PixelConvention::kOpenCv);

/// The label pass that BOP's files (mask/, mask_visib/, scene_gt_info.json) follow under
/// `pixels`: `opencv`, the pass at this project's pixel centres, itself; for the toolkit's
/// convention a second pass through sampling_camera(), rendered into `storage` (its buffers
/// reused, as LabelRenderer::render_into says) and returned.
const RenderedFrame& bop_label_pass(const LabelRenderer& renderer, const Intrinsics& camera,
                                    const std::vector<GtInstance>& instances,
                                    const std::vector<ExtraInstance>& extras,
                                    PixelConvention pixels, const RenderedFrame& opencv,
                                    RenderedFrame& storage);

}  // namespace rdpn
