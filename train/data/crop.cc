#include "train/data/crop.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "render/util/error.h"

namespace rdpn::train {

CropBox crop_box_from_bbox(const double bbox_xywh[4], int image_width, int image_height,
                           const ZoomInOptions& options, Rng* rng) {
  const double w = std::max(bbox_xywh[2], 1.0), h = std::max(bbox_xywh[3], 1.0);
  // BOP boxes have w = max - min over pixel indices: the centre pixel coordinate is x + w / 2.
  Eigen::Vector2d centre(bbox_xywh[0] + 0.5 * w, bbox_xywh[1] + 0.5 * h);
  double scale = 1.0;
  if (rng) {
    scale = 1.0 + options.scale_jitter * rng->uniform(-1.0, 1.0);
    centre.x() += w * options.shift_jitter * rng->uniform(-1.0, 1.0);
    centre.y() += h * options.shift_jitter * rng->uniform(-1.0, 1.0);
  }
  CropBox box;
  box.centre = centre;
  box.side = std::min(std::max(w, h) * options.pad_scale * scale,
                      static_cast<double>(std::max(image_width, image_height)));
  return box;
}

cv::Rect crop_source_rect(const CropBox& box) {
  const double half = 0.5 * box.side;
  const int x0 = static_cast<int>(std::floor(box.centre.x() - half)) - 2;
  const int y0 = static_cast<int>(std::floor(box.centre.y() - half)) - 2;
  const int x1 = static_cast<int>(std::ceil(box.centre.x() + half)) + 3;
  const int y1 = static_cast<int>(std::ceil(box.centre.y() + half)) + 3;
  return {x0, y0, x1 - x0, y1 - y0};
}

Eigen::Matrix3d crop_affine(const CropBox& box, int n) {
  RDPN_CHECK(box.side > 0 && n > 0) << "side " << box.side << ", n " << n;
  const double a = n / box.side, offset = 0.5 * n - 0.5;
  Eigen::Matrix3d affine;
  affine << a, 0, offset - a * box.centre.x(), 0, a, offset - a * box.centre.y(), 0, 0, 1;
  return affine;
}

Intrinsics crop_intrinsics(const Intrinsics& k_org, const Eigen::Matrix3d& affine, int n) {
  const Eigen::Matrix3d k = affine * k_org.K();
  Intrinsics out;
  out.fx = k(0, 0);
  out.fy = k(1, 1);
  out.cx = k(0, 2);
  out.cy = k(1, 2);
  out.width = out.height = n;
  return out;
}

namespace {
cv::Mat warp(const cv::Mat& image, const Eigen::Matrix3d& affine, int n, int flags,
             const cv::Point& origin) {
  cv::Matx23d m(affine(0, 0), affine(0, 1), affine(0, 2), affine(1, 0), affine(1, 1), affine(1, 2));
  if (origin != cv::Point(0, 0)) {
    // warpAffine samples the source at inverse(m) x; the window's pixels are the image's less
    // the origin. invertAffineTransform is the inversion warpAffine makes itself, and taking an
    // integer off the inverse's offset is exact (the offset is the crop's top left, which the
    // window holds), so every crop pixel reads the same source pixel as from the whole image.
    cv::Matx23d inverse;
    cv::invertAffineTransform(m, inverse);
    inverse(0, 2) -= origin.x;
    inverse(1, 2) -= origin.y;
    m = inverse;
    flags |= cv::WARP_INVERSE_MAP;
  }
  cv::Mat out;
  cv::warpAffine(image, out, m, cv::Size(n, n), flags, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}
}  // namespace

cv::Mat warp_bilinear(const cv::Mat& image, const Eigen::Matrix3d& affine, int n,
                      const cv::Point& origin) {
  return warp(image, affine, n, cv::INTER_LINEAR, origin);
}

cv::Mat warp_nearest(const cv::Mat& image, const Eigen::Matrix3d& affine, int n,
                     const cv::Point& origin) {
  return warp(image, affine, n, cv::INTER_NEAREST, origin);
}

cv::Mat back_project_depth(const cv::Mat& depth_mm, const Intrinsics& k) {
  RDPN_CHECK(depth_mm.type() == CV_32F) << "type " << depth_mm.type();
  cv::Mat xyz(depth_mm.size(), CV_32FC3);
  for (int v = 0; v < depth_mm.rows; ++v) {
    const float* d = depth_mm.ptr<float>(v);
    cv::Vec3f* out = xyz.ptr<cv::Vec3f>(v);
    for (int u = 0; u < depth_mm.cols; ++u) {
      if (d[u] <= 0) {
        out[u] = cv::Vec3f(0, 0, 0);
        continue;
      }
      const Eigen::Vector3d p = k.back_project(u, v, d[u]);
      out[u] = cv::Vec3f(static_cast<float>(p.x()), static_cast<float>(p.y()),
                         static_cast<float>(p.z()));
    }
  }
  return xyz;
}

cv::Mat uv_map(const Eigen::Matrix3d& affine, int n, int image_width, int image_height) {
  const Eigen::Matrix3d inverse = affine.inverse();
  cv::Mat uv(n, n, CV_32FC2);
  for (int v = 0; v < n; ++v) {
    for (int u = 0; u < n; ++u) {
      const Eigen::Vector3d p = inverse * Eigen::Vector3d(u, v, 1);
      uv.at<cv::Vec2f>(v, u) = cv::Vec2f(static_cast<float>(p.x() / image_width),
                                         static_cast<float>(p.y() / image_height));
    }
  }
  return uv;
}

}  // namespace rdpn::train
