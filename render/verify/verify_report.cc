// The verification report (verify.h): pictures of the labels of a sample of images and
// index.md with the table. Every file is written atomically.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "render/io/image_io.h"
#include "render/util/atomic_file.h"
#include "render/util/error.h"
#include "render/verify/palette.h"
#include "render/verify/verify.h"

namespace rdpn {
namespace fs = std::filesystem;

namespace {

void legend(cv::Mat& image, const std::string& text) {
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  // As large as 1/1200 of the width, smaller where the text would not fit.
  double scale = std::max(0.3, image.cols / 1200.0);
  int baseline = 0;
  const int text_width = cv::getTextSize(text, font, scale, 1, &baseline).width;
  if (text_width > image.cols - 12) scale *= (image.cols - 12.0) / text_width;
  const cv::Point origin(6, image.rows - 8);
  cv::putText(image, text, origin, font, scale, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(image, text, origin, font, scale, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
}

std::string format_mm(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.3g", value);
  return buffer;
}

/// Values in [0, 1] (negative: background, drawn black) through a colour map.
cv::Mat heat_map(const std::vector<float>& unit, int width, int height, int colormap) {
  cv::Mat grey(height, width, CV_8U);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const float value = unit[static_cast<size_t>(v) * width + u];
      grey.at<uint8_t>(v, u) = static_cast<uint8_t>(std::lround(std::clamp(value, 0.f, 1.f) * 255));
    }
  }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, colormap);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      if (unit[static_cast<size_t>(v) * width + u] < 0) colour.at<cv::Vec3b>(v, u) = {0, 0, 0};
    }
  }
  return colour;
}

struct Picture {
  std::string file;  // name inside the report folder
  std::string title;
};

class FrameDrawer {
 public:
  FrameDrawer(const VerifyFrame& f, const DatasetVerifier& verifier)
      : f_(f),
        o_(verifier.options()),
        db_(verifier.db()),
        w_(f.stored.width),
        h_(f.stored.height),
        n_(static_cast<uint32_t>(f.gt.size())) {}

  cv::Mat regions() const {
    cv::Mat image(h_, w_, CV_8UC3, cv::Scalar(0, 0, 0));
    for_labelled([&](int u, int v, size_t i, size_t) {
      if (f_.stored.region[i] > 0) {
        image.at<cv::Vec3b>(v, u) = anchor_colour(static_cast<int>(f_.stored.region[i]) - 1);
      }
    });
    legend(image, "region: colour per anchor (render/verify/palette.h)");
    return image;
  }

  cv::Mat residual_magnitude() const {
    std::vector<float> magnitude(pixels(), -1.f);
    float largest = 0;
    for_labelled([&](int, int, size_t i, size_t) {
      const float m = std::sqrt(f_.stored.res_x[i] * f_.stored.res_x[i] +
                                f_.stored.res_y[i] * f_.stored.res_y[i] +
                                f_.stored.res_z[i] * f_.stored.res_z[i]);
      magnitude[i] = m;
      largest = std::max(largest, m);
    });
    for (float& m : magnitude) {
      if (m >= 0) m = largest > 0 ? m / largest : 0.f;
    }
    cv::Mat image = heat_map(magnitude, w_, h_, cv::COLORMAP_VIRIDIS);
    legend(image, "|residual|: 0 .. " + format_mm(largest) + " mm");
    return image;
  }

  cv::Mat object_coordinates() const {
    cv::Mat image(h_, w_, CV_8UC3, cv::Scalar(0, 0, 0));
    for_labelled([&](int u, int v, size_t i, size_t g) {
      const ModelInfo& info = db_.at(f_.gt[g].obj_id).info;
      const Eigen::Vector3d obj(f_.stored.obj_x[i], f_.stored.obj_y[i], f_.stored.obj_z[i]);
      cv::Vec3b colour;
      for (int c = 0; c < 3; ++c) {
        const double size = info.size_mm[c] > 0 ? info.size_mm[c] : 1.0;
        const double unit = std::clamp((obj[c] - info.min_mm[c]) / size, 0.0, 1.0);
        colour[2 - c] = static_cast<uint8_t>(std::lround(unit * 255));  // X red, Y green, Z blue
      }
      image.at<cv::Vec3b>(v, u) = colour;
    });
    legend(image, "obj coords: (X, Y, Z) -> (R, G, B) over the model bbox");
    return image;
  }

  /// |R obj + t - backproject(label depth)| over 2 x the tolerance (red: twice the tolerance).
  cv::Mat geometry_error() const {
    std::vector<float> unit(pixels(), -1.f);
    double largest = 0;
    const Intrinsics& k = f_.camera.intrinsics;
    for_labelled([&](int u, int v, size_t i, size_t g) {
      const Eigen::Vector3d obj(f_.stored.obj_x[i], f_.stored.obj_y[i], f_.stored.obj_z[i]);
      const double error =
          (f_.gt[g].cam_from_obj.apply(obj) - k.back_project(u, v, f_.stored.depth_mm[i])).norm();
      largest = std::max(largest, error);
      unit[i] = static_cast<float>(error / (2 * o_.geometry_tol_mm));
    });
    cv::Mat image = heat_map(unit, w_, h_, cv::COLORMAP_JET);
    legend(image, "geometry error (label depth): 0 .. " + format_mm(2 * o_.geometry_tol_mm) +
                      " mm, max " + format_mm(largest) + " mm");
    return image;
  }

  /// |z of R obj + t - PNG depth| over 2 x the per-pixel tolerance; grey: no PNG depth.
  cv::Mat depth_png_error() const {
    std::vector<float> unit(pixels(), -1.f);
    std::vector<uint8_t> missing(pixels(), 0);
    double largest = 0;
    const double scale = f_.camera.depth_scale;
    for_labelled([&](int, int, size_t i, size_t g) {
      const double z_png = f_.depth_png_mm[i];
      if (z_png <= 0) {
        missing[i] = 1;
        return;
      }
      const Eigen::Vector3d obj(f_.stored.obj_x[i], f_.stored.obj_y[i], f_.stored.obj_z[i]);
      const double error = std::abs(f_.gt[g].cam_from_obj.apply(obj).z() - z_png);
      const double tolerance = scale / 2 + o_.depth_png_extra_mm + o_.depth_png_rel * z_png;
      largest = std::max(largest, error);
      unit[i] = static_cast<float>(error / (2 * tolerance));
    });
    cv::Mat image = heat_map(unit, w_, h_, cv::COLORMAP_JET);
    for (size_t i = 0; i < pixels(); ++i) {
      if (missing[i])
        image.at<cv::Vec3b>(static_cast<int>(i / w_), static_cast<int>(i % w_)) = {128, 128, 128};
    }
    legend(image, "PNG depth error: 0 .. 2 x tolerance (" + format_mm(scale) + "/2 mm), max " +
                      format_mm(largest) + " mm");
    return image;
  }

  /// mask_visib blended over the RGB image (grey depth where there is none), mask contours.
  cv::Mat mask_overlay() const {
    cv::Mat base;
    if (!f_.rgb.empty() && f_.rgb.cols == w_ && f_.rgb.rows == h_) {
      cv::Mat rgb8 = f_.rgb;
      if (rgb8.depth() == CV_16U) rgb8.convertTo(rgb8, CV_8U, 1.0 / 257);
      if (rgb8.channels() == 1)
        cv::cvtColor(rgb8, base, cv::COLOR_GRAY2BGR);
      else if (rgb8.channels() == 4)
        cv::cvtColor(rgb8, base, cv::COLOR_BGRA2BGR);
      else
        base = rgb8.clone();
    } else {
      base = depth_grey();
    }
    for (uint32_t g = 0; g < n_; ++g) {
      const cv::Vec3b colour = instance_colour(static_cast<int>(g));
      for (int v = 0; v < h_; ++v) {
        for (int u = 0; u < w_; ++u) {
          if (!f_.mask_visib[g].at<uint8_t>(v, u)) continue;
          cv::Vec3b& pixel = base.at<cv::Vec3b>(v, u);
          for (int c = 0; c < 3; ++c) pixel[c] = static_cast<uint8_t>((pixel[c] + colour[c]) / 2);
        }
      }
    }
    for (uint32_t g = 0; g < n_; ++g) {
      std::vector<std::vector<cv::Point>> contours;
      cv::findContours(f_.mask[g].clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
      const cv::Vec3b c = instance_colour(static_cast<int>(g));
      cv::drawContours(base, contours, -1, cv::Scalar(c[0], c[1], c[2]), 1, cv::LINE_8);
      if (!contours.empty()) {
        const cv::Rect box = cv::boundingRect(contours.front());
        cv::putText(base, std::to_string(g), box.tl() + cv::Point(2, 12), cv::FONT_HERSHEY_SIMPLEX,
                    0.4, cv::Scalar(c[0], c[1], c[2]), 1, cv::LINE_AA);
      }
    }
    legend(base, "mask_visib filled, mask outlined, per gt id");
    return base;
  }

  /// Where the stored labels differ from the labels rendered at the GT poses: red = instance,
  /// yellow = region, orange = coordinates beyond the tolerance; grey = agreeing object pixels.
  cv::Mat rendered_difference() const {
    cv::Mat image(h_, w_, CV_8UC3, cv::Scalar(0, 0, 0));
    const LabelImage& s = f_.stored;
    const LabelImage& r = f_.rendered.labels;
    for (int v = 0; v < h_; ++v) {
      for (int u = 0; u < w_; ++u) {
        const size_t i = static_cast<size_t>(v) * w_ + u;
        cv::Vec3b& pixel = image.at<cv::Vec3b>(v, u);
        if (s.instance[i] != f_.reference_instance[i]) {
          pixel = {0, 0, 255};
        } else if (s.instance[i] != 0) {
          const double error =
              std::max({std::abs(s.obj_x[i] - r.obj_x[i]), std::abs(s.obj_y[i] - r.obj_y[i]),
                        std::abs(s.obj_z[i] - r.obj_z[i])});
          if (s.region[i] != r.region[i])
            pixel = {0, 255, 255};
          else if (!(error <= o_.labels_tol_mm))
            pixel = {0, 128, 255};
          else
            pixel = {90, 90, 90};
        }
      }
    }
    legend(image, "vs rendering: red instance, yellow region, orange coords, grey equal");
    return image;
  }

 private:
  size_t pixels() const { return static_cast<size_t>(w_) * h_; }

  /// Calls fn(u, v, index, gt_id) for every pixel of a known instance of the stored labels.
  template <typename Fn>
  void for_labelled(Fn fn) const {
    for (int v = 0; v < h_; ++v) {
      for (int u = 0; u < w_; ++u) {
        const size_t i = static_cast<size_t>(v) * w_ + u;
        const uint32_t id = f_.stored.instance[i];
        if (id == 0 || id > n_) continue;
        fn(u, v, i, static_cast<size_t>(id - 1));
      }
    }
  }

  cv::Mat depth_grey() const {
    float lo = 1e30f, hi = 0;
    for (float z : f_.depth_png_mm) {
      if (z <= 0) continue;
      lo = std::min(lo, z);
      hi = std::max(hi, z);
    }
    cv::Mat grey(h_, w_, CV_8U, cv::Scalar(0));
    for (size_t i = 0; i < pixels(); ++i) {
      const float z = f_.depth_png_mm[i];
      if (z <= 0 || hi <= lo) continue;
      grey.at<uint8_t>(static_cast<int>(i / w_), static_cast<int>(i % w_)) =
          static_cast<uint8_t>(230 - std::lround(180 * (z - lo) / (hi - lo)));
    }
    cv::Mat bgr;
    cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
    return bgr;
  }

  const VerifyFrame& f_;
  const VerifyOptions& o_;
  const ObjectDb& db_;
  int w_, h_;
  uint32_t n_;
};

/// Images to draw: those with failures first, then spread evenly over the others.
std::vector<VerifiedImage> sample_images(const std::vector<VerifiedImage>& images, int count) {
  std::vector<VerifiedImage> chosen, passing;
  for (const VerifiedImage& image : images) {
    if (image.failed_checks > 0 && static_cast<int>(chosen.size()) < count) {
      chosen.push_back(image);
    } else if (image.failed_checks == 0) {
      passing.push_back(image);
    }
  }
  const size_t wanted = std::min(passing.size(), static_cast<size_t>(std::max(0, count)) -
                                                     std::min(chosen.size(), size_t(count)));
  std::set<size_t> picked;
  for (size_t j = 0; j < wanted; ++j) picked.insert(j * passing.size() / wanted);
  for (size_t index : picked) chosen.push_back(passing[index]);
  return chosen;
}

std::string image_stem(const VerifiedImage& image) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "scene%06d_im%06d", image.scene_id, image.im_id);
  return buffer;
}

}  // namespace

fs::path write_verify_report(const DatasetVerifier& verifier, const VerifyResult& result,
                             const ReportOptions& options) {
  ensure_writable_directory(options.dir);
  const VerifyOptions& o = verifier.options();
  std::ostringstream md;
  md << "# Label verification: " << (o.dataset_dir / o.split).string() << "\n\n"
     << (result.passed() ? "**PASS**" : "**FAIL**") << "\n\n"
     << format_verify_markdown(result) << "\n";
  const std::vector<VerifiedImage> sample = sample_images(result.images, options.max_images);
  if (!sample.empty()) {
    md << "## Pictures\n\nRegion map (one fixed colour per anchor), residual magnitude, object "
          "coordinates as colour (normalised by the model bbox), geometry error against the "
          "label depth and against the PNG depth (blue 0, red twice the tolerance; grey: no PNG "
          "depth), difference to the labels rendered at the GT poses, and the masks over the RGB "
          "image.\n";
  }
  for (const VerifiedImage& image : sample) {
    const VerifyFrame f = verifier.load_frame(image.scene_id, image.im_id);
    const FrameDrawer draw(f, verifier);
    const std::string stem = image_stem(image);
    const std::vector<std::pair<Picture, cv::Mat>> pictures = {
        {{stem + "_regions.png", "regions"}, draw.regions()},
        {{stem + "_residual.png", "|residual|"}, draw.residual_magnitude()},
        {{stem + "_obj_coords.png", "object coordinates"}, draw.object_coordinates()},
        {{stem + "_geometry_error.png", "geometry error (label depth)"}, draw.geometry_error()},
        {{stem + "_depth_png_error.png", "geometry error (PNG depth)"}, draw.depth_png_error()},
        {{stem + "_vs_rendered.png", "stored vs rendered labels"}, draw.rendered_difference()},
        {{stem + "_masks.png", "masks over RGB"}, draw.mask_overlay()},
    };
    md << "\n### scene " << image.scene_id << ", im " << image.im_id << ": "
       << (image.failed_checks ? std::to_string(image.failed_checks) + " checks failed"
                               : std::string("all checks pass"))
       << "\n\n";
    for (const auto& [picture, mat] : pictures) {
      write_image(options.dir / picture.file, mat);
      md << "![" << picture.title << "](" << picture.file << ")\n";
    }
  }
  const fs::path index = options.dir / "index.md";
  write_file_atomic(index, md.str());
  return index;
}

}  // namespace rdpn
