#pragma once
// The crop of one instance (DESIGN.md section 5): a square box in the full image, the affine A
// that maps it to an N x N crop, K_crop = A K, and the maps made with it. Pixel convention as
// everywhere (render/geometry/camera.h): pixel (u, v) has its centre at image coordinates (u, v).
//
// A maps full-image coordinates to crop coordinates: the square of side s centred at c covers the
// N crop pixels exactly (its edge c - s / 2 is crop pixel 0's left edge, at -0.5), so
//   u_crop = (u - c_x) * N / s + N / 2 - 0.5,  and c maps to the crop's centre (N - 1) / 2.
// Projecting a camera point with K_crop = A K gives A applied to its projection with K.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "render/geometry/camera.h"
#include "render/util/random.h"

namespace rdpn::train {

/// A square crop box in full-image coordinates: centre (pixel-centre convention) and side (pixels).
struct CropBox {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double side = 0;
};

/// Dynamic Zoom-In (GDR-Net / CDPN): box (x, y, w, h) with w = max - min as BOP stores it.
struct ZoomInOptions {
  double scale_jitter = 0.25;  // side scaled by U[1 - j, 1 + j]
  double shift_jitter = 0.25;  // centre shifted by U[-j, j] x (w, h)
  double pad_scale = 1.5;      // side = pad_scale x max(w, h)
};

/// The crop box of a BOP box (x, y, w, h): centre of the box, side pad_scale x max(w, h),
/// clipped to max(image width, height). With `rng`, Dynamic Zoom-In jitter (training);
/// without, the plain box (test time).
CropBox crop_box_from_bbox(const double bbox_xywh[4], int image_width, int image_height,
                           const ZoomInOptions& options, Rng* rng);

/// The 3x3 affine A (last row 0 0 1) mapping full-image coordinates to an n x n crop of `box`.
Eigen::Matrix3d crop_affine(const CropBox& box, int n);

/// The pixels the warps below read for a crop of `box` at any output size n, with a margin:
/// [x, x + width) x [y, y + height) of the whole image, not clipped to it. A window of the image
/// that holds them gives the whole image's warps (their `origin`).
cv::Rect crop_source_rect(const CropBox& box);

/// K_crop = A K as intrinsics of the n x n crop.
Intrinsics crop_intrinsics(const Intrinsics& k_org, const Eigen::Matrix3d& affine, int n);

/// Warps a colour image (any type) to the n x n crop, bilinear, constant 0 outside. `image` may
/// be a window of the whole image whose pixel (0, 0) is image pixel `origin` (integers; `affine`
/// still maps whole-image coordinates): wherever the crop reads pixels inside the window, the
/// result is bit-identical to the warp of the whole image.
cv::Mat warp_bilinear(const cv::Mat& image, const Eigen::Matrix3d& affine, int n,
                      const cv::Point& origin = {0, 0});
/// Warps a label or depth image to the n x n crop with nearest neighbour (never blends across
/// depth edges or between labels), 0 outside; `origin` as above.
cv::Mat warp_nearest(const cv::Mat& image, const Eigen::Matrix3d& affine, int n,
                     const cv::Point& origin = {0, 0});

/// Camera xyz map (CV_32FC3, mm) of a crop's depth (CV_32F, mm, 0 = none): pixel (u, v) at depth
/// d goes to d K^-1 (u, v, 1) with the given intrinsics; 0 where depth is 0.
cv::Mat back_project_depth(const cv::Mat& depth_mm, const Intrinsics& k);

/// UV map (CV_32FC2) of an n x n crop: the full-image coordinates (u, v) of each crop pixel
/// centre, divided by (image_width, image_height), so in [0, 1] inside the image.
cv::Mat uv_map(const Eigen::Matrix3d& affine, int n, int image_width, int image_height);

}  // namespace rdpn::train
