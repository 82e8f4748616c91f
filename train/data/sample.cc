#include "train/data/sample.h"

#include <opencv2/imgproc.hpp>

#include "render/util/error.h"
#include "train/data/pose_encoding.h"

namespace rdpn::train {

void set_frame_labels(const LabelImage& labels, Frame* frame) {
  const int w = labels.width, h = labels.height;
  frame->instance = cv::Mat(h, w, CV_32F);
  frame->obj_xyz = cv::Mat(h, w, CV_32FC3);
  for (int v = 0; v < h; ++v) {
    float* inst = frame->instance.ptr<float>(v);
    cv::Vec3f* xyz = frame->obj_xyz.ptr<cv::Vec3f>(v);
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      inst[u] = static_cast<float>(labels.instance[i]);
      xyz[u] = cv::Vec3f(labels.obj_x[i], labels.obj_y[i], labels.obj_z[i]);
    }
  }
}

torch::Tensor to_chw(const cv::Mat& image) {
  RDPN_CHECK(image.depth() == CV_32F && image.isContinuous());
  return torch::from_blob(image.data, {image.rows, image.cols, image.channels()}, torch::kFloat32)
      .permute({2, 0, 1})
      .clone();
}

namespace {

torch::Tensor xyz_tensor(const cv::Mat& depth_mm, const Intrinsics& k, double scale_mm) {
  cv::Mat xyz = back_project_depth(depth_mm, k);
  xyz /= scale_mm;
  return to_chw(xyz);
}

torch::Tensor matrix_tensor(const Eigen::Matrix3d& m) {
  auto t = torch::empty({3, 3});
  auto a = t.accessor<float, 2>();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a[i][j] = static_cast<float>(m(i, j));
  return t;
}

}  // namespace

namespace {

// The network inputs of a crop (rgb, xyz maps, UV, k_org, box); with `augment_rng`, background
// replacement (where `instance` is 0) and colour and depth augmentation; with
// options.head_inputs_only, only the pose head's (SampleOptions). The maps may be a window of the
// image, at `origin` (Frame); `k` is the whole image's camera.
void fill_inputs(Sample& sample, const cv::Mat& bgr_full, const cv::Mat& depth_mm,
                 const cv::Point& origin, const Intrinsics& k, const cv::Mat* instance,
                 const CropBox& box, const SampleOptions& options, Rng* augment_rng) {
  const int n = options.input_size, m = n / 4, f = n / 8;
  const Eigen::Matrix3d a_n = crop_affine(box, n), a_m = crop_affine(box, m),
                        a_f = crop_affine(box, f);
  // Camera xyz maps at a size: nearest-neighbour depth, back-projected with K_crop of that
  // resolution (or with K_org for the ablation).
  const auto xyz_at = [&](const Eigen::Matrix3d& affine, int size) {
    cv::Mat depth = warp_nearest(depth_mm, affine, size, origin);
    if (augment_rng) augment_depth(depth, options.augment, *augment_rng);
    const Intrinsics k_used = options.k_crop ? crop_intrinsics(k, affine, size) : k;
    const double zoom = options.xyz_zoom ? n / box.side : 1.0;
    return xyz_tensor(depth, k_used, options.xyz_scale_mm * zoom);
  };
  sample.uv = to_chw(uv_map(a_m, m, k.width, k.height));
  sample.k_org = matrix_tensor(k.K());
  sample.box = torch::tensor({box.centre.x(), box.centre.y(), box.side}, torch::kFloat32);
  if (options.head_inputs_only) {
    RDPN_CHECK(augment_rng == nullptr) << "head_inputs_only with augmentation";
    sample.rgb = torch::zeros({3, n, n});
    sample.xyz = torch::zeros({3, n, n});
    sample.xyz_fuse = torch::zeros({3, f, f});
    sample.xyz_out = xyz_at(a_m, m);
    return;
  }
  // RGB: warp, optional background replacement and colour jitter, BGR -> RGB / 255.
  cv::Mat bgr = warp_bilinear(bgr_full, a_n, n, origin);
  if (augment_rng) {
    if (instance) {
      cv::Mat background = warp_nearest(*instance, a_n, n, origin) == 0;
      replace_background(bgr, background, options.augment, *augment_rng);
    }
    augment_colour(bgr, options.augment, *augment_rng);
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  rgb.convertTo(rgb, CV_32FC3, 1.0 / 255.0);
  sample.rgb = to_chw(rgb);

  sample.xyz = xyz_at(a_n, n);
  sample.xyz_fuse = xyz_at(a_f, f);
  sample.xyz_out = xyz_at(a_m, m);
}

}  // namespace

Sample make_test_sample(const cv::Mat& bgr, const cv::Mat& depth_mm, const Intrinsics& k,
                        const double bbox_xywh[4], int64_t obj_row, const SampleOptions& options) {
  RDPN_CHECK(options.input_size % 32 == 0) << "input size " << options.input_size;
  const CropBox box = crop_box_from_bbox(bbox_xywh, k.width, k.height, options.zoom, nullptr);
  Sample sample;
  fill_inputs(sample, bgr, depth_mm, cv::Point(0, 0), k, nullptr, box, options, nullptr);
  sample.obj_row = obj_row;
  return sample;
}

Sample make_sample(const Frame& frame, int gt_index, const double bbox_xywh[4],
                   const ObjectEntry& object, int64_t obj_row, const SampleOptions& options,
                   Rng* rng) {
  const CropBox box =
      crop_box_from_bbox(bbox_xywh, frame.k.width, frame.k.height, options.zoom, rng);
  return make_sample_in_box(frame, gt_index, box, object, obj_row, options, rng);
}

Sample make_sample_in_box(const Frame& frame, int gt_index, const CropBox& box,
                          const ObjectEntry& object, int64_t obj_row, const SampleOptions& options,
                          Rng* rng) {
  const int n = options.input_size, m = n / 4;
  RDPN_CHECK(n % 32 == 0) << "input size " << n;
  RDPN_CHECK(gt_index >= 0 && gt_index < static_cast<int>(frame.gt.size()));
  const Eigen::Matrix3d a_m = crop_affine(box, m);
  const bool augment = rng != nullptr && options.augment.enabled;
  Sample sample;
  fill_inputs(sample, frame.bgr, frame.depth_mm, frame.origin, frame.k, &frame.instance, box,
              options, augment ? rng : nullptr);

  // Targets at m x m from the exact labels: visible mask, nearest-anchor region, residual.
  const cv::Mat instance = warp_nearest(frame.instance, a_m, m, frame.origin);
  const cv::Mat obj_xyz = warp_nearest(frame.obj_xyz, a_m, m, frame.origin);
  sample.mask = torch::zeros({1, m, m});
  sample.region = torch::zeros({m, m}, torch::kInt64);
  sample.residual = torch::zeros({3, m, m});
  sample.coord = torch::zeros({3, m, m});
  auto mask = sample.mask.accessor<float, 3>();
  auto region = sample.region.accessor<int64_t, 2>();
  auto residual = sample.residual.accessor<float, 3>();
  auto coord = sample.coord.accessor<float, 3>();
  for (int v = 0; v < m; ++v) {
    for (int u = 0; u < m; ++u) {
      if (instance.at<float>(v, u) != static_cast<float>(gt_index + 1)) continue;
      const cv::Vec3f p = obj_xyz.at<cv::Vec3f>(v, u);
      const Eigen::Vector3f x(p[0], p[1], p[2]);
      mask[0][v][u] = 1;
      for (int c = 0; c < 3; ++c)
        coord[c][v][u] = static_cast<float>((x[c] - object.centre_mm[c]) / object.scale_mm[c]);
      if (object.anchors.size() == 0) continue;
      const int nearest = object.anchors.nearest(x);
      region[v][u] = 1 + nearest;
      for (int c = 0; c < 3; ++c)
        residual[c][v][u] =
            static_cast<float>((x[c] - object.anchors[nearest][c]) / object.scale_mm[c]);
    }
  }

  const Pose& cam_from_obj = frame.gt[gt_index].cam_from_obj;
  sample.rot_allo = matrix_tensor(allocentric_from_egocentric(cam_from_obj.R, cam_from_obj.t_mm));
  sample.t_mm = torch::tensor({cam_from_obj.t_mm.x(), cam_from_obj.t_mm.y(), cam_from_obj.t_mm.z()},
                              torch::kFloat32);
  const Eigen::Vector3d site = site_encode(cam_from_obj.t_mm, frame.k, box, n);
  sample.site = torch::tensor({site.x(), site.y(), site.z()}, torch::kFloat32);
  sample.obj_row = obj_row;
  return sample;
}

}  // namespace rdpn::train
