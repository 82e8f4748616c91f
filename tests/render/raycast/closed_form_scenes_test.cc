// Scenes with closed-form answers: a plane at known depth, a sphere's silhouette area, a cube's
// object coordinates at every pixel.
#include <gtest/gtest.h>

#include <cmath>

#include "render/raycast/label_renderer.h"
#include "tests/render/test_meshes.h"

namespace rdpn {
namespace {

Intrinsics test_camera() {
  Intrinsics camera = Intrinsics::lmo();
  return camera;
}

TEST(ClosedFormScenes, PlaneAtKnownDepthGivesExactZEverywhere) {
  ObjectDb db;
  db.add(test::make_model(1, test::make_quad(-5000, -5000, 5000, 5000), 8));
  const LabelRenderer renderer(db);
  const Intrinsics camera = test_camera();
  GtInstance plane{1, {}};
  plane.cam_from_obj.t_mm = {0, 0, 750.0};
  for (TraceMode mode : {TraceMode::kPacket16, TraceMode::kSingle}) {
    LabelPassOptions options;
    options.trace_mode = mode;
    const RenderedFrame frame = renderer.render(camera, {plane}, options);
    double worst_depth = 0, worst_xy = 0;
    size_t labelled = 0;
    for (int v = 0; v < camera.height; ++v) {
      for (int u = 0; u < camera.width; ++u) {
        const size_t i = static_cast<size_t>(v) * camera.width + u;
        ASSERT_EQ(frame.labels.instance[i], 1u) << "pixel " << u << "," << v;
        ++labelled;
        worst_depth = std::max(worst_depth, std::abs(frame.labels.depth_mm[i] - 750.0));
        const Eigen::Vector3d expected = camera.back_project(u, v, 750.0);
        worst_xy = std::max({worst_xy, std::abs(frame.labels.obj_x[i] - expected.x()),
                             std::abs(frame.labels.obj_y[i] - expected.y())});
        EXPECT_EQ(frame.labels.obj_z[i], 0.f);
      }
    }
    EXPECT_EQ(labelled, static_cast<size_t>(camera.width) * camera.height);
    // float32 carries 24 bits: 750 mm is resolved to 6e-5 mm.
    EXPECT_LE(worst_depth, 1e-4) << "depth";
    EXPECT_LE(worst_xy, 1e-3) << "object x, y";
  }
}

// Area, in normalised image coordinates (z = 1 plane), of the projection of a sphere of radius r
// whose centre is at distance d from the camera, at angle theta from the optical axis:
// an ellipse of area pi sin^2(a) cos(a) / (cos^2(theta) - sin^2(a))^(3/2), sin(a) = r / d.
double sphere_projected_area(double r, double d, double theta) {
  const double sin_a = r / d, cos_a = std::sqrt(1 - sin_a * sin_a);
  const double c2 = std::cos(theta) * std::cos(theta);
  return M_PI * sin_a * sin_a * cos_a / std::pow(c2 - sin_a * sin_a, 1.5);
}

TEST(ClosedFormScenes, SphereSilhouetteMatchesAnalyticArea) {
  const float radius = 60.f;
  ObjectDb db;
  db.add(test::make_model(1, test::make_uv_sphere(radius, 720, 360), 8));
  const LabelRenderer renderer(db);
  Intrinsics camera = test_camera();
  struct Case {
    Eigen::Vector3d centre;
  };
  for (const Case& c : {Case{{0, 0, 600}}, Case{{150, -90, 700}}, Case{{-40, 60, 400}}}) {
    GtInstance sphere{1, {}};
    sphere.cam_from_obj.t_mm = c.centre;
    const RenderedFrame frame = renderer.render(camera, {sphere});
    size_t pixels = 0;
    for (uint32_t id : frame.labels.instance) pixels += id == 1;
    const double d = c.centre.norm();
    const double theta = std::acos(c.centre.z() / d);
    const double expected = sphere_projected_area(radius, d, theta) * camera.fx * camera.fy;
    EXPECT_NEAR(static_cast<double>(pixels), expected, 0.005 * expected)
        << "sphere at " << c.centre.transpose();
    EXPECT_EQ(frame.amodal[0].px_count_all, static_cast<int>(pixels));
  }
}

// Analytic first hit of a ray with an axis-aligned box (slab method), object frame.
bool ray_box(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
             const Eigen::Vector3d& half, double& t_hit) {
  double t0 = 0, t1 = 1e30;
  for (int axis = 0; axis < 3; ++axis) {
    const double inv = 1.0 / direction(axis);
    double near = (-half(axis) - origin(axis)) * inv, far = (half(axis) - origin(axis)) * inv;
    if (near > far) std::swap(near, far);
    t0 = std::max(t0, near);
    t1 = std::min(t1, far);
  }
  t_hit = t0;
  return t0 <= t1;
}

TEST(ClosedFormScenes, CubeObjectCoordinatesMatchAnalyticOnes) {
  const Eigen::Vector3d size(80, 80, 80);
  ObjectDb db;
  db.add(test::make_model(3, test::make_box(80, 80, 80), 16));
  const LabelRenderer renderer(db);
  const Intrinsics camera = test_camera();
  GtInstance cube{3, {}};
  cube.cam_from_obj.R =
      (Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, 2, 3).normalized())).toRotationMatrix();
  cube.cam_from_obj.t_mm = {30, -20, 520};
  const RenderedFrame frame = renderer.render(camera, {cube});
  const Pose obj_from_cam = cube.cam_from_obj.inverse();
  double worst = 0;
  int labelled = 0, disagreements = 0;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const size_t i = static_cast<size_t>(v) * camera.width + u;
      const Eigen::Vector3d origin = obj_from_cam.t_mm;
      const Eigen::Vector3d direction = obj_from_cam.R * camera.ray_direction_z1(u, v);
      double t = 0;
      const bool hit = ray_box(origin, direction, size / 2, t);
      if (hit != (frame.labels.instance[i] == 1)) {
        ++disagreements;
        continue;
      }
      if (!hit) continue;
      ++labelled;
      const Eigen::Vector3d expected = origin + t * direction;
      const Eigen::Vector3d got(frame.labels.obj_x[i], frame.labels.obj_y[i],
                                frame.labels.obj_z[i]);
      worst = std::max(worst, (got - expected).cwiseAbs().maxCoeff());
      EXPECT_NEAR(frame.labels.depth_mm[i], t, 1e-3);  // direction has z = 1 in the camera
    }
  }
  EXPECT_GT(labelled, 10000);
  EXPECT_EQ(disagreements, 0);
  EXPECT_LE(worst, 1e-3) << "worst object-coordinate error (mm)";
}

}  // namespace
}  // namespace rdpn
