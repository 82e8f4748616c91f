// rdpn_report: BOP results CSV, BOP detections JSON, curve plots and pose overlays.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "render/models/object_db.h"
#include "render/raycast/label_renderer.h"
#include "render/util/error.h"
#include "tests/render/error_of.h"
#include "tests/render/test_meshes.h"
#include "tests/render/test_paths.h"
#include "train/report/bop_results.h"
#include "train/report/curve_plot.h"
#include "train/report/detections.h"
#include "train/report/pose_overlay.h"

namespace rdpn::report {
namespace {
namespace fs = std::filesystem;

using test::error_of;
using test::write_text;

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

/// Files in `dir` whose name starts with ".tmp-".
std::vector<std::string> temporary_files(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(".tmp-", 0) == 0) names.push_back(name);
  }
  return names;
}

Eigen::Matrix3d rotation(double angle, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

// --- BOP results CSV -------------------------------------------------------------------------

std::vector<PoseEstimate> sample_estimates() {
  std::vector<PoseEstimate> estimates;
  int n = 0;
  for (int scene : {1, 48}) {
    for (int im : {0, 7, 1234}) {
      const double time = scene == 1 ? 0.123456789 + im : -1;
      for (int obj : {1, 5, 15}) {
        PoseEstimate e;
        e.scene_id = scene;
        e.im_id = im;
        e.obj_id = obj;
        e.score = 1.0 / (1 + n);
        e.cam_from_obj.R = rotation(0.1 + 1.37 * n, Eigen::Vector3d(1, 2 + n, -3));
        e.cam_from_obj.t_mm = Eigen::Vector3d(-123.456789 + n, 1e-7 * n, 987.654321);
        e.time_s = time;
        estimates.push_back(e);
        ++n;
      }
    }
  }
  return estimates;
}

TEST(ReportBopResults, RoundTripHeaderAndNoTemporaryFile) {
  const fs::path dir = test::fresh_temp_dir();
  const fs::path file = dir / "rdpn_lmo-test.csv";
  const std::vector<PoseEstimate> written = sample_estimates();
  write_bop_results(file, written);
  EXPECT_TRUE(temporary_files(dir).empty());

  const std::string text = read_text(file);
  EXPECT_EQ(text.substr(0, text.find('\n')), "scene_id,im_id,obj_id,score,R,t,time");
  // Every data line: 7 comma-separated fields, 9 numbers in R, 3 in t.
  std::istringstream lines(text);
  std::string line;
  std::getline(lines, line);
  int count = 0;
  while (std::getline(lines, line)) {
    ++count;
    std::vector<std::string> fields;
    std::stringstream fields_in(line);
    for (std::string f; std::getline(fields_in, f, ',');) fields.push_back(f);
    ASSERT_EQ(fields.size(), 7u) << line;
    std::istringstream r(fields[4]), t(fields[5]);
    int nr = 0, nt = 0;
    for (double x; r >> x;) ++nr;
    for (double x; t >> x;) ++nt;
    EXPECT_EQ(nr, 9) << line;
    EXPECT_EQ(nt, 3) << line;
  }
  EXPECT_EQ(count, static_cast<int>(written.size()));

  const std::vector<PoseEstimate> read = read_bop_results(file);
  ASSERT_EQ(read.size(), written.size());
  for (size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(read[i].scene_id, written[i].scene_id);
    EXPECT_EQ(read[i].im_id, written[i].im_id);
    EXPECT_EQ(read[i].obj_id, written[i].obj_id);
    EXPECT_NEAR(read[i].score, written[i].score, 1e-6 * std::abs(written[i].score));
    EXPECT_NEAR(read[i].time_s, written[i].time_s, 1e-6 * std::abs(written[i].time_s));
    for (int j = 0; j < 9; ++j) {
      EXPECT_NEAR(read[i].cam_from_obj.R(j / 3, j % 3), written[i].cam_from_obj.R(j / 3, j % 3),
                  1e-12);
    }
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(read[i].cam_from_obj.t_mm(j), written[i].cam_from_obj.t_mm(j),
                  1e-6 * std::max(1.0, std::abs(written[i].cam_from_obj.t_mm(j))));
    }
  }
}

TEST(ReportBopResults, ReadsBopToolkitStyleLines) {
  const fs::path file = test::fresh_temp_dir() / "toolkit.csv";
  // As bop_toolkit's save_bop_results writes them (Python str() numbers), with CRLF endings.
  write_text(file,
             "scene_id,im_id,obj_id,score,R,t,time\r\n"
             "2,3,8,0.5,1.0 0.0 0.0 0.0 -1.0 0.0 0.0 0.0 -1.0,10.5 -2e-3 700.0,1.25\r\n");
  const std::vector<PoseEstimate> read = read_bop_results(file);
  ASSERT_EQ(read.size(), 1u);
  EXPECT_EQ(read[0].scene_id, 2);
  EXPECT_EQ(read[0].im_id, 3);
  EXPECT_EQ(read[0].obj_id, 8);
  EXPECT_EQ(read[0].score, 0.5);
  EXPECT_EQ(read[0].cam_from_obj.R(1, 1), -1.0);
  EXPECT_EQ(read[0].cam_from_obj.t_mm.y(), -2e-3);
  EXPECT_EQ(read[0].time_s, 1.25);
}

TEST(ReportBopResults, MalformedLinesNameFileLineAndField) {
  const fs::path dir = test::fresh_temp_dir();
  const fs::path file = dir / "bad.csv";
  const std::string good = "1,2,3,0.9,1 0 0 0 1 0 0 0 1,0 0 500,0.1\n";
  write_text(file, std::string(kBopResultsHeader) + "\n" + good +
                       "1,2,4,0.9,1 0 0 0 1 0 0 0,0 0 500,0.1\n");
  std::string message = error_of([&] { read_bop_results(file); });
  EXPECT_NE(message.find(file.string()), std::string::npos) << message;
  EXPECT_NE(message.find("line 3"), std::string::npos) << message;
  EXPECT_NE(message.find(": R:"), std::string::npos) << message;
  EXPECT_NE(message.find("9 numbers"), std::string::npos) << message;

  write_text(file, std::string(kBopResultsHeader) + "\n" + good + good +
                       "1,2,4,0.9,1 0 0 0 1 0 0 0 1,0 0 500\n");
  message = error_of([&] { read_bop_results(file); });
  EXPECT_NE(message.find("line 4"), std::string::npos) << message;
  EXPECT_NE(message.find("7 comma-separated fields"), std::string::npos) << message;

  write_text(file, good + "1,x,4,0.9,1 0 0 0 1 0 0 0 1,0 0 500,0.1\n");
  message = error_of([&] { read_bop_results(file); });
  EXPECT_NE(message.find("line 2: im_id"), std::string::npos) << message;

  write_text(file, good + "1,2,4,0.9,1 0 0 0 1 0 0 0 1,0 zero 500,0.1\n");
  message = error_of([&] { read_bop_results(file); });
  EXPECT_NE(message.find("line 2: t[1]"), std::string::npos) << message;

  const fs::path missing = dir / "missing.csv";
  message = error_of([&] { read_bop_results(missing); });
  EXPECT_NE(message.find(missing.string()), std::string::npos) << message;
}

TEST(ReportBopResults, WriterRejectsInconsistentTimesAndLeavesNothing) {
  const fs::path dir = test::fresh_temp_dir();
  const fs::path file = dir / "times.csv";
  std::vector<PoseEstimate> estimates = sample_estimates();
  estimates[1].time_s = estimates[0].time_s + 0.5;  // same image as estimate 0
  const std::string message = error_of([&] { write_bop_results(file, estimates); });
  EXPECT_NE(message.find(file.string()), std::string::npos) << message;
  EXPECT_NE(message.find("estimate 1"), std::string::npos) << message;
  EXPECT_NE(message.find("time"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(file));
  EXPECT_TRUE(temporary_files(dir).empty());

  estimates = sample_estimates();
  estimates[2].cam_from_obj.t_mm.x() = std::nan("");
  EXPECT_NE(error_of([&] { write_bop_results(file, estimates); }).find("estimate 2"),
            std::string::npos);
}

// --- BOP detections JSON ---------------------------------------------------------------------

const char* kDetections = R"([
  {"scene_id": 2, "image_id": 5, "category_id": 8, "bbox": [10, 20, 30, 40], "score": 0.4,
   "time": 0.25, "segmentation": {"counts": "abc", "size": [480, 640]}},
  {"scene_id": 2, "image_id": 5, "category_id": 8, "bbox": [11, 21, 31, 41], "score": 0.9,
   "time": 0.25},
  {"scene_id": 1, "image_id": 9, "category_id": 1, "bbox": [1.5, 2.5, 3.5, 4.5], "score": 0.7,
   "time": 0.5},
  {"scene_id": 2, "image_id": 5, "category_id": 8, "bbox": [12, 22, 32, 42], "score": 0.9,
   "time": 0.25},
  {"scene_id": 2, "image_id": 5, "category_id": 3, "bbox": [0, 0, 5, 5], "score": 0.1,
   "time": 0.25},
  {"scene_id": 1, "image_id": 9, "category_id": 1, "bbox": [0, 0, 1, 1], "score": 0.8}
])";

TEST(ReportDetections, ParsesAndSelectsTop1OrAll) {
  const fs::path file = test::fresh_temp_dir() / "detections.json";
  write_text(file, kDetections);
  const std::vector<Detection> read = read_detections(file);
  ASSERT_EQ(read.size(), 6u);
  EXPECT_EQ(read[0].scene_id, 2);
  EXPECT_EQ(read[0].im_id, 5);
  EXPECT_EQ(read[0].obj_id, 8);
  EXPECT_EQ(read[0].bbox_xywh, (std::array<double, 4>{10, 20, 30, 40}));
  EXPECT_EQ(read[0].score, 0.4);
  EXPECT_EQ(read[0].time_s, 0.25);
  EXPECT_EQ(read[2].bbox_xywh[3], 4.5);
  EXPECT_EQ(read[5].time_s, 0.0);  // time absent

  const std::vector<Detection> top1 = select_detections(read, true);
  ASSERT_EQ(top1.size(), 3u);
  // (1, 9, 1): 0.8 beats 0.7.
  EXPECT_EQ(top1[0].scene_id, 1);
  EXPECT_EQ(top1[0].score, 0.8);
  EXPECT_EQ(top1[0].bbox_xywh[2], 1.0);
  // (2, 5, 3) before (2, 5, 8).
  EXPECT_EQ(top1[1].obj_id, 3);
  // (2, 5, 8): two at 0.9, the first in the file wins.
  EXPECT_EQ(top1[2].obj_id, 8);
  EXPECT_EQ(top1[2].score, 0.9);
  EXPECT_EQ(top1[2].bbox_xywh[0], 11.0);

  const std::vector<Detection> all = select_detections(read, false);
  ASSERT_EQ(all.size(), 6u);
  const std::vector<double> x0 = {0, 1.5, 0, 11, 12, 10};  // identifies each detection
  for (size_t i = 0; i < all.size(); ++i) EXPECT_EQ(all[i].bbox_xywh[0], x0[i]) << i;
}

TEST(ReportDetections, ErrorsNameFileIndexAndKey) {
  const fs::path dir = test::fresh_temp_dir();
  const fs::path file = dir / "bad.json";
  struct Case {
    std::string element;
    std::string key;
  };
  const std::string good =
      R"({"scene_id": 1, "image_id": 2, "category_id": 3, "bbox": [0, 0, 1, 1], "score": 1})";
  const std::vector<Case> cases = {
      {R"({"scene_id": 1, "category_id": 3, "bbox": [0, 0, 1, 1], "score": 1})", "image_id"},
      {R"({"scene_id": 1, "image_id": 2, "category_id": 3, "bbox": [0, 0, 1, 1], "score": "x"})",
       "score"},
      {R"({"scene_id": 1, "image_id": 2, "category_id": 3.5, "bbox": [0, 0, 1, 1], "score": 1})",
       "category_id"},
      {R"({"scene_id": 1, "image_id": 2, "category_id": 3, "bbox": [0, 0, 1], "score": 1})",
       "bbox"},
      {R"({"scene_id": 1, "image_id": 2, "category_id": 3, "bbox": [0, 0, 1, 1]})", "score"},
      {R"({"scene_id": 1, "image_id": 2, "category_id": 3, "bbox": [0, 0, 1, 1], "score": 1,
           "time": "soon"})",
       "time"},
  };
  for (const Case& c : cases) {
    write_text(file, "[" + good + ", " + good + ", " + c.element + "]");
    const std::string message = error_of([&] { read_detections(file); });
    EXPECT_NE(message.find(file.string()), std::string::npos) << message;
    EXPECT_NE(message.find("[2]"), std::string::npos) << message;
    EXPECT_NE(message.find(c.key), std::string::npos) << message;
  }
  write_text(file, good);  // not a list
  EXPECT_NE(error_of([&] { read_detections(file); }).find("a list"), std::string::npos);
  EXPECT_NE(error_of([&] { read_detections(dir / "none.json"); }).find("none.json"),
            std::string::npos);
}

// --- curve plot ------------------------------------------------------------------------------

TEST(ReportCurvePlot, WritesANonTrivialPngOfTheGivenSize) {
  const fs::path dir = test::fresh_temp_dir();
  const fs::path png = dir / "add.png";
  std::vector<Curve> curves(3);
  for (size_t c = 0; c < curves.size(); ++c) {
    curves[c].label = "object " + std::to_string(c + 1);
    for (int i = 0; i <= 20; ++i) {
      const double x = 0.01 * i;  // 0 .. 0.2 (fractions of the diameter)
      curves[c].points.emplace_back(x, 1 - std::exp(-x * (10 + 15 * c)));
    }
  }
  write_curve_plot(png, "ADD(-S) accuracy", "threshold (fraction of diameter)", curves, 640, 400);
  EXPECT_TRUE(temporary_files(dir).empty());
  const cv::Mat image = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, 640);
  EXPECT_EQ(image.rows, 400);
  // Each curve's colour appears (lines are 2 px wide, so their centre pixels are exact).
  for (size_t c = 0; c < curves.size(); ++c) {
    const cv::Scalar colour = curve_colour(c);
    cv::Mat match;
    cv::inRange(image, colour, colour, match);
    EXPECT_GT(cv::countNonZero(match), 50) << "curve " << c;
  }
  std::set<int> colours;
  for (int v = 0; v < image.rows; v += 2) {
    for (int u = 0; u < image.cols; u += 2) {
      const cv::Vec3b p = image.at<cv::Vec3b>(v, u);
      colours.insert(p[0] << 16 | p[1] << 8 | p[2]);
    }
  }
  EXPECT_GT(colours.size(), 5u);
  EXPECT_NE(error_of([&] { write_curve_plot(png, "t", "x", curves, 10, 10); }), "");
}

TEST(ReportCurvePlot, DrawsDegenerateInputs) {
  // No curves, one point, a constant threshold, NaN: still a plot.
  std::vector<Curve> curves = {{"empty", {}}, {"one", {{5, 0.5}}}, {"nan", {{5, std::nan("")}}}};
  const cv::Mat image = make_curve_plot("t", "x", curves, 400, 300);
  EXPECT_EQ(image.size(), cv::Size(400, 300));
  EXPECT_EQ(make_curve_plot("t", "x", {}, 400, 300).size(), cv::Size(400, 300));
}

// --- pose overlays ---------------------------------------------------------------------------

class ReportOverlay : public ::testing::Test {
 protected:
  static constexpr float kSx = 120, kSy = 80, kSz = 40;

  ReportOverlay() : renderer_(make_db()) {
    k_.fx = 500;
    k_.fy = 450;
    k_.cx = 161.3;
    k_.cy = 118.6;
    k_.width = 320;
    k_.height = 240;
  }

  const ObjectDb& make_db() {
    db_.add(test::make_model(1, test::make_box(kSx, kSy, kSz), 8));
    db_.add(test::make_model(2, test::make_box(30, 30, 30), 8));
    return db_;
  }

  /// The box rotated 90 degrees about the optical axis, 600 mm in front of the camera, so only
  /// its front face (z = 600 - kSz / 2) is visible: a rectangle fx * kSy / z by fy * kSx / z.
  Pose box_pose() const {
    Pose pose;
    pose.R = rotation(M_PI / 2, Eigen::Vector3d::UnitZ());
    pose.t_mm = Eigen::Vector3d(0, 0, 600);
    return pose;
  }

  ObjectDb db_;
  LabelRenderer renderer_;
  Intrinsics k_;
};

TEST_F(ReportOverlay, SilhouetteMatchesTheProjectedFace) {
  const cv::Mat mask = render_silhouette(renderer_, 1, box_pose(), k_);
  ASSERT_EQ(mask.type(), CV_8U);
  ASSERT_EQ(mask.size(), cv::Size(k_.width, k_.height));
  double lo = 0, hi = 0;
  cv::minMaxLoc(mask, &lo, &hi);
  EXPECT_EQ(lo, 0);
  EXPECT_EQ(hi, 1);
  const double z = 600 - kSz / 2;
  const double w = k_.fx * kSy / z, h = k_.fy * kSx / z;  // rotated: y extent along u
  const double area = w * h;
  EXPECT_NEAR(cv::countNonZero(mask), area, 0.03 * area);
  const cv::Rect box = cv::boundingRect(mask);
  EXPECT_NEAR(box.x, k_.cx - w / 2, 1.0);
  EXPECT_NEAR(box.y, k_.cy - h / 2, 1.0);
  EXPECT_NEAR(box.width, w, 1.5);
  EXPECT_NEAR(box.height, h, 1.5);

  // Behind the camera: empty; unknown object: an error naming obj_id.
  Pose behind = box_pose();
  behind.t_mm.z() = -600;
  EXPECT_EQ(cv::countNonZero(render_silhouette(renderer_, 1, behind, k_)), 0);
  EXPECT_NE(error_of([&] { render_silhouette(renderer_, 9, box_pose(), k_); }).find("obj_id"),
            std::string::npos);
}

TEST_F(ReportOverlay, OutlinesTouchOnlyPixelsNearTheContour) {
  const cv::Mat mask = render_silhouette(renderer_, 1, box_pose(), k_);
  // Boundary pixels: silhouette pixels with a 4-neighbour outside it.
  cv::Mat eroded;
  cv::erode(mask, eroded, cv::getStructuringElement(cv::MORPH_CROSS, {3, 3}), {-1, -1}, 1,
            cv::BORDER_CONSTANT, cv::Scalar(0));
  const cv::Mat boundary = mask - eroded;
  ASSERT_GT(cv::countNonZero(boundary), 100);
  cv::Mat distance;  // to the nearest boundary pixel
  cv::distanceTransform(boundary == 0, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);

  cv::Mat image(k_.height, k_.width, CV_8UC3, cv::Scalar(90, 100, 110));
  image(cv::Rect(0, 0, 40, 40)).setTo(cv::Scalar(10, 200, 30));  // not uniform
  const cv::Scalar colour(0, 0, 255);
  for (int thickness : {1, 2, 4}) {
    const cv::Mat drawn = draw_outlines(image, renderer_, k_, {{1, box_pose(), colour}}, thickness);
    ASSERT_EQ(drawn.type(), CV_8UC3);
    ASSERT_EQ(drawn.size(), image.size());
    int changed = 0, far = 0, wrong_colour = 0;
    cv::Mat changed_mask(image.size(), CV_8U, cv::Scalar(0));
    for (int v = 0; v < image.rows; ++v) {
      for (int u = 0; u < image.cols; ++u) {
        const cv::Vec3b before = image.at<cv::Vec3b>(v, u), after = drawn.at<cv::Vec3b>(v, u);
        if (before == after) continue;
        ++changed;
        changed_mask.at<uint8_t>(v, u) = 1;
        if (distance.at<float>(v, u) > thickness + 1) ++far;
        if (after != cv::Vec3b(0, 0, 255)) ++wrong_colour;
      }
    }
    EXPECT_EQ(far, 0) << "thickness " << thickness;
    EXPECT_EQ(wrong_colour, 0) << "thickness " << thickness;
    // The outline follows the whole contour: every boundary pixel is drawn over or next to it.
    cv::Mat near_changed;
    cv::dilate(changed_mask, near_changed, cv::Mat::ones(3, 3, CV_8U));
    EXPECT_EQ(cv::countNonZero(boundary & (near_changed == 0)), 0) << "thickness " << thickness;
    EXPECT_GT(changed, cv::countNonZero(boundary) * 0.9);
  }
  // The input is left alone; a wrong image size is an error.
  EXPECT_EQ(image.at<cv::Vec3b>(k_.height / 2, k_.width / 2), cv::Vec3b(90, 100, 110));
  EXPECT_NE(error_of([&] { draw_outlines(image(cv::Rect(0, 0, 100, 100)), renderer_, k_, {}); }),
            "");
}

TEST_F(ReportOverlay, PredictionOverlayAndSheet) {
  const cv::Mat image(k_.height, k_.width, CV_8UC3, cv::Scalar(60, 60, 60));
  Pose shifted = box_pose();
  shifted.t_mm.x() += 15;
  Pose small;
  small.t_mm = Eigen::Vector3d(-100, -60, 500);
  const cv::Mat overlay =
      draw_prediction_overlay(image, renderer_, k_, {{1, shifted, {}}, {2, small, {}}},
                              {{1, box_pose(), {}}}, PredictionOverlayOptions{2, true, true});
  cv::Mat green, blue;
  cv::inRange(overlay, kPredictedColour, kPredictedColour, green);
  cv::inRange(overlay, kTrueColour, kTrueColour, blue);
  EXPECT_GT(cv::countNonZero(green), 200);
  EXPECT_GT(cv::countNonZero(blue), 100);

  const fs::path dir = test::fresh_temp_dir();
  const fs::path file = dir / "overlays.jpg";
  write_overlay_sheet(file, {overlay, image, overlay}, {"a", "b", "c"}, 2, 200);
  EXPECT_TRUE(temporary_files(dir).empty());
  const cv::Mat sheet = cv::imread(file.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(sheet.empty());
  EXPECT_EQ(sheet.cols, 400);
  EXPECT_EQ(sheet.rows, 2 * 150);
  EXPECT_NE(error_of([&] { write_overlay_sheet(file, {overlay}, {"a", "b"}); }), "");
  EXPECT_NE(error_of([&] { write_overlay_sheet(file, {}, {}); }), "");
}

}  // namespace
}  // namespace rdpn::report
