// The PBR integrator's light sampling against quadrature: the clamped-cosine integral of an area
// light (Lambert's formula on the clipped polygon), solid-angle sampling of a rectangle, GGX
// reflection sampling against its density; and the estimators built on them (the analytic
// Lambert term with its control variate, multiple importance sampling of glossy highlights,
// solid-angle sampling) converging to the image of the plain estimator; and adaptive sampling
// leaving every silhouette pixel its full sample count.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

#include "render/appearance/materials.h"
#include "render/appearance/pbr_brdf.h"
#include "render/appearance/pbr_lights.h"
#include "render/appearance/pbr_renderer.h"
#include "render/appearance/pbr_sampling.h"
#include "render/util/random.h"
#include "tests/render/test_meshes.h"

namespace rdpn {
namespace {

pbr::AreaGeometry geometry_of(const AreaLight& light) {
  Lighting lighting;
  lighting.area_lights = {light};
  return pbr::area_geometries(lighting).at(0);
}

// Midpoint quadrature over the light's area of integrand(w) * |cos_light| / d^2.
template <typename F>
double quadrature(const pbr::AreaGeometry& light, const Eigen::Vector3f& org, F integrand) {
  const int n = 600;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector3d y = light.corner.cast<double>() +
                                (i + 0.5) / n * light.edge_u.cast<double>() +
                                (j + 0.5) / n * light.edge_v.cast<double>();
      const Eigen::Vector3d d = y - org.cast<double>();
      const double d2 = d.squaredNorm();
      const Eigen::Vector3d w = d / std::sqrt(d2);
      sum += integrand(w) * std::abs(light.normal.cast<double>().dot(w)) / d2;
    }
  }
  return sum * light.area / (static_cast<double>(n) * n);
}

struct Configuration {
  const char* name;
  Eigen::Vector3f org, normal;
};

// A 600 x 400 mm light 500 mm above the origin facing down, seen from points above, beside
// and below its plane's horizon, with normals that see all, part or none of it.
const AreaLight kLight = AreaLight::facing({0, 0, 500}, {0, 0, -1}, 600, 400, {1, 1, 1});
const Configuration kConfigurations[] = {
    {"below, facing up", {0, 0, 0}, {0, 0, 1}},
    {"off to the side, tilted", {700, -200, 100}, Eigen::Vector3f(-0.5f, 0.2f, 1.f).normalized()},
    {"straddling the horizon", {100, 50, 0}, {1, 0, 0}},
    {"mostly below the horizon", {0, 0, 0}, Eigen::Vector3f(1.f, 0.f, -0.3f).normalized()},
    {"facing away", {0, 0, 0}, {0, 0, -1}},
    {"far away", {5000, 4000, -3000}, Eigen::Vector3f(-1.f, -1.f, 1.f).normalized()},
};

TEST(LightSampling, ClampedCosineIntegralMatchesQuadrature) {
  const pbr::AreaGeometry light = geometry_of(kLight);
  for (const Configuration& c : kConfigurations) {
    const double expected = quadrature(light, c.org, [&](const Eigen::Vector3d& w) {
      return std::max(0.0, c.normal.cast<double>().dot(w));
    });
    const double got = pbr::clamped_cosine_integral(light, c.org, c.normal);
    EXPECT_NEAR(got, expected, 1e-3 * std::max(expected, 1e-3)) << c.name;
  }
  // The back side of the emitter: the same integral (the caller decides which side emits).
  EXPECT_NEAR(pbr::clamped_cosine_integral(light, {0, 0, 1000}, {0, 0, -1}),
              pbr::clamped_cosine_integral(light, {0, 0, 0}, {0, 0, 1}), 1e-5);
}

TEST(LightSampling, SolidAngleSamplesLieOnTheLightUniformlyInSolidAngle) {
  const pbr::AreaGeometry light = geometry_of(kLight);
  ASSERT_TRUE(light.rectangle);
  for (const Configuration& c : kConfigurations) {
    const double solid_angle = quadrature(light, c.org, [](const Eigen::Vector3d&) { return 1.0; });
    const double clamped = quadrature(light, c.org, [&](const Eigen::Vector3d& w) {
      return std::max(0.0, c.normal.cast<double>().dot(w));
    });
    // A 64 x 64 grid of (a, b): the estimate of the clamped cosine integral.
    const int n = 64;
    double estimate = 0;
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        Eigen::Vector3f target;
        float omega = 0;
        ASSERT_TRUE(pbr::sample_rectangle_solid_angle(light, c.org, (i + 0.5f) / n, (j + 0.5f) / n,
                                                      target, omega))
            << c.name;
        EXPECT_NEAR(omega, solid_angle, 1e-3 * solid_angle) << c.name;
        const Eigen::Vector3f rel = target - light.corner;
        EXPECT_NEAR(rel.dot(light.normal), 0.f, 1e-2f) << c.name << ": in the light's plane";
        EXPECT_GE(rel.dot(light.unit_u), -1e-2f) << c.name;
        EXPECT_LE(rel.dot(light.unit_u), light.length_u + 1e-2f) << c.name;
        EXPECT_GE(rel.dot(light.unit_v), -1e-2f) << c.name;
        EXPECT_LE(rel.dot(light.unit_v), light.length_v + 1e-2f) << c.name;
        const Eigen::Vector3f w = (target - c.org).normalized();
        estimate += omega * std::max(0.f, c.normal.dot(w));
      }
    }
    estimate /= n * n;
    EXPECT_NEAR(estimate, clamped, 3e-3 * std::max(clamped, 1e-3)) << c.name;
  }
  // Nearly in the light's plane: refused (the caller samples by area).
  Eigen::Vector3f target;
  float omega = 0;
  EXPECT_FALSE(pbr::sample_rectangle_solid_angle(light, {2000, 0, 500}, 0.5f, 0.5f, target, omega));
}

TEST(LightSampling, ProgressivePointsAreStratifiedAtEveryPowerOfTwoPrefix) {
  for (uint32_t seed : {0u, 1u, 0xDEADBEEFu, 123456789u}) {
    for (int k = 0; k <= 8; ++k) {
      const uint32_t n = 1u << k;
      // Every elementary grid of n cells (2^a x 2^b, a + b = k) holds one point per cell.
      for (int a = 0; a <= k; ++a) {
        const uint32_t cols = 1u << a, rows = n / cols;
        std::vector<int> count(n, 0);
        for (uint32_t i = 0; i < n; ++i) {
          float x = -1, y = -1;
          pbr::progressive_point(i, seed, x, y);
          ASSERT_GE(x, 0.f);
          ASSERT_LT(x, 1.f);
          ASSERT_GE(y, 0.f);
          ASSERT_LT(y, 1.f);
          ++count[static_cast<uint32_t>(y * rows) * cols + static_cast<uint32_t>(x * cols)];
        }
        for (uint32_t c = 0; c < n; ++c) {
          ASSERT_EQ(count[c], 1) << "seed " << seed << ", " << n << " points, grid " << cols
                                 << " x " << rows << ", cell " << c;
        }
      }
    }
  }
  // Seeds scramble: two seeds give different points.
  float x0, y0, x1, y1;
  pbr::progressive_point(3, 1, x0, y0);
  pbr::progressive_point(3, 2, x1, y1);
  EXPECT_TRUE(x0 != x1 || y0 != y1);
}

pbr::Surface glossy_surface(float alpha, float view_deg) {
  pbr::Surface s;
  s.p = Eigen::Vector3f::Zero();
  s.ng = s.ns = Eigen::Vector3f::UnitZ();
  const float t = view_deg * static_cast<float>(M_PI) / 180.f;
  s.wo = Eigen::Vector3f(std::sin(t), 0.f, std::cos(t));
  s.diffuse = Eigen::Vector3f::Zero();
  s.f0 = Eigen::Vector3f::Constant(0.04f);
  s.f90 = 1.f;
  s.alpha = alpha;
  s.roughness = std::sqrt(alpha);
  return s;
}

TEST(LightSampling, GgxReflectionSamplesFollowTheirDensity) {
  for (float alpha : {0.05f, 0.3f, 0.8f}) {
    for (float view_deg : {0.f, 45.f, 75.f}) {
      const pbr::Surface s = glossy_surface(alpha, view_deg);
      const Eigen::Vector3f mirror = 2.f * s.ns.dot(s.wo) * s.ns - s.wo;
      // A cone around the mirror direction holding about half the lobe.
      const float cone_cos = std::cos(std::min(1.2f, 1.5f * alpha + 0.02f));
      const int n = 200;
      int inside = 0;
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
          const Eigen::Vector3f wi = pbr::sample_ggx_reflection(s, (i + 0.5f) / n, (j + 0.5f) / n);
          ASSERT_NEAR(wi.norm(), 1.f, 1e-4f);
          if (wi.dot(mirror) >= cone_cos) ++inside;
        }
      }
      // The density's mass in the cone, by quadrature over the cone (uniform in solid angle).
      Eigen::Vector3f t, b;
      t = mirror.unitOrthogonal();
      b = mirror.cross(t);
      const int m = 400;
      double mass = 0;
      for (int i = 0; i < m; ++i) {
        for (int j = 0; j < m; ++j) {
          const double z = 1.0 - (i + 0.5) / m * (1.0 - cone_cos);
          const double phi = 2 * M_PI * (j + 0.5) / m;
          const double r = std::sqrt(std::max(0.0, 1 - z * z));
          const Eigen::Vector3f w =
              (static_cast<float>(r * std::cos(phi)) * t +
               static_cast<float>(r * std::sin(phi)) * b + static_cast<float>(z) * mirror)
                  .normalized();
          mass += pbr::ggx_reflection_pdf(s, w);
        }
      }
      mass *= 2 * M_PI * (1.0 - cone_cos) / (static_cast<double>(m) * m);
      EXPECT_NEAR(static_cast<double>(inside) / (n * n), mass, 0.01)
          << "alpha " << alpha << ", view " << view_deg << " deg";
    }
  }
}

// A 40 x 30 window of a 160 x 120 camera with LM-O's field of view, centred on (cu, cv).
Intrinsics window(double cu, double cv) {
  Intrinsics camera;
  camera.fx = camera.fy = 143.0;
  camera.cx = 79.5 - (cu - 20);
  camera.cy = 59.5 - (cv - 15);
  camera.width = 40;
  camera.height = 30;
  return camera;
}

// A glossy floor and a glossy sphere on it under a large area light beside the camera: the
// floor shows the light's highlight and the sphere's soft shadow.
struct GlossyScene {
  ObjectDb db;
  std::unique_ptr<LabelRenderer> labels;
  std::unique_ptr<PbrRenderer> pbr;
  std::vector<GtInstance> instances;
  std::vector<ExtraInstance> extras;
  std::vector<Material> materials;
  Lighting lighting;
  GlossyScene() {
    TriangleMesh sphere = test::make_uv_sphere(60, 48, 24);
    for (const Eigen::Vector3f& v : sphere.vertices_mm) sphere.normals.push_back(v.normalized());
    db.add(test::make_model(1, sphere, 8));
    labels = std::make_unique<LabelRenderer>(db);
    const int floor = labels->add_extra_mesh(test::make_quad(-0.5f, -0.5f, 0.5f, 0.5f, 2));
    pbr = std::make_unique<PbrRenderer>(*labels);
    GtInstance ball{1, {}};
    ball.cam_from_obj.t_mm = {0, 40, 700};
    instances = {ball};
    ExtraInstance plane;
    plane.mesh = floor;
    // The floor under the ball (normal towards the camera and up, -y).
    plane.cam_from_obj.R = Eigen::AngleAxisd(-1.2, Eigen::Vector3d::UnitX()).matrix();
    plane.cam_from_obj.t_mm = {0, 100, 700};
    plane.scale = {3000, 3000, 1};
    extras = {plane};
    Material glossy;
    glossy.albedo = AlbedoSource::kConstant;
    glossy.base_color = {0.6f, 0.5f, 0.4f};
    glossy.roughness = 0.3f;
    glossy.specular = 0.6f;
    glossy.metallic = 0.2f;
    Material floor_material = glossy;
    floor_material.base_color = {0.3f, 0.4f, 0.3f};
    floor_material.roughness = 0.25f;
    materials = {glossy, floor_material};
    lighting.environment = {0.02f, 0.02f, 0.02f};
    lighting.area_lights = {AreaLight::facing({0, -700, 900},
                                              Eigen::Vector3d(0, 1, -0.2).normalized(), 600, 600,
                                              Eigen::Vector3f(4.f, 4.f, 4.f))};
  }
  cv::Mat render(const Intrinsics& camera, const PbrOptions& options, uint64_t seed = 3) const {
    return pbr->render_linear(camera, instances, extras, materials, lighting, options, seed);
  }
};

double mean_relative_difference(const cv::Mat& a, const cv::Mat& b) {
  return cv::norm(a, b, cv::NORM_L1) / std::max(cv::norm(b, cv::NORM_L1), 1e-12);
}

TEST(PbrLightSampling, AnalyticDiffuseIsExactUnderAnUnhiddenAreaLight) {
  // A Lambertian plane under a rectangle (no occluder): with the analytic term one sample per
  // pixel is the exact answer; the sampled estimator is not.
  ObjectDb db;
  db.add(test::make_model(1, test::make_quad(-3000, -3000, 3000, 3000), 4));
  LabelRenderer labels(db);
  PbrRenderer renderer(labels);
  GtInstance plane{1, {}};
  plane.cam_from_obj.t_mm = {0, 0, 800};
  Material lambert;
  lambert.albedo = AlbedoSource::kConstant;
  lambert.base_color = Eigen::Vector3f::Constant(0.5f);
  lambert.specular = 0;
  lambert.metallic = 0;
  Lighting lighting;
  lighting.environment.setZero();
  lighting.area_lights = {
      AreaLight::facing({0, 0, 300}, {0, 0, 1}, 400, 300, Eigen::Vector3f(2.f, 2.f, 2.f))};
  PbrOptions options;
  options.samples_per_pixel = 1;
  const Intrinsics camera = window(20, 15);
  const cv::Mat analytic =
      renderer.render_linear(camera, {plane}, {}, {lambert}, lighting, options, 1);
  options.analytic_diffuse = false;
  const cv::Mat sampled =
      renderer.render_linear(camera, {plane}, {}, {lambert}, lighting, options, 1);
  double worst_analytic = 0, worst_sampled = 0;
  const pbr::AreaGeometry light = geometry_of(lighting.area_lights[0]);
  for (int v = 0; v < camera.height; v += 3) {
    for (int u = 0; u < camera.width; u += 3) {
      const Eigen::Vector3d p = camera.back_project(u, v, 800);
      const double expected =
          0.5 / M_PI * 2.0 * quadrature(light, p.cast<float>(), [](const Eigen::Vector3d& w) {
            return std::max(0.0, -w.z());  // the plane's normal faces the camera (-z)
          });
      worst_analytic =
          std::max(worst_analytic, std::abs(analytic.at<cv::Vec3f>(v, u)[0] - expected) / expected);
      worst_sampled =
          std::max(worst_sampled, std::abs(sampled.at<cv::Vec3f>(v, u)[0] - expected) / expected);
    }
  }
  EXPECT_LT(worst_analytic, 2e-3);
  EXPECT_GT(worst_sampled, 2e-2) << "one light sample per pixel is noisy without the analytic term";
}

TEST(PbrLightSampling, EveryEstimatorConvergesToTheSameImage) {
  const GlossyScene scene;
  // Windows on the floor's highlight, the ball's soft shadow and the ball itself.
  for (const auto& centre : {std::pair<double, double>{80, 95}, {80, 75}, {80, 55}}) {
    const Intrinsics camera = window(centre.first, centre.second);
    PbrOptions plain;
    plain.samples_per_pixel = 64;
    plain.area_light_samples = 16;
    plain.analytic_diffuse = false;
    plain.specular_mis = false;
    plain.solid_angle_sampling = false;
    const cv::Mat reference = scene.render(camera, plain);
    struct Variant {
      const char* name;
      bool analytic, mis, solid_angle;
    };
    for (const Variant& v :
         {Variant{"analytic diffuse", true, false, false},
          Variant{"specular MIS", false, true, false}, Variant{"solid angle", false, false, true},
          Variant{"all three", true, true, true}}) {
      PbrOptions options = plain;
      options.analytic_diffuse = v.analytic;
      options.specular_mis = v.mis;
      options.solid_angle_sampling = v.solid_angle;
      const cv::Mat image = scene.render(camera, options, 5);
      const cv::Scalar a = cv::mean(image), b = cv::mean(reference);
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(a[c], b[c], 0.01 * b[c]) << v.name << ", window at v " << centre.second;
      }
      EXPECT_LT(mean_relative_difference(image, reference), 0.03)
          << v.name << ", window at v " << centre.second;
    }
  }
}

TEST(PbrLightSampling, MisTakesTheNoiseOutOfAGlossyHighlight) {
  const GlossyScene scene;
  const Intrinsics camera = window(80, 95);  // the floor's highlight
  PbrOptions options;
  options.samples_per_pixel = 4;
  options.analytic_diffuse = true;
  PbrOptions reference_options = options;
  reference_options.samples_per_pixel = 256;
  const cv::Mat reference = scene.render(camera, reference_options);
  options.specular_mis = false;
  const double light_only = mean_relative_difference(scene.render(camera, options, 7), reference);
  options.specular_mis = true;
  const double mis = mean_relative_difference(scene.render(camera, options, 7), reference);
  EXPECT_LT(mis, 0.7 * light_only) << "light sampling " << light_only << ", MIS " << mis;
}

TEST(PbrLightSampling, AdaptiveSamplingGivesSilhouettePixelsEverySample) {
  const GlossyScene scene;
  Intrinsics camera = window(80, 60);
  LabelPassOptions label_options;
  label_options.amodal = false;
  const RenderedFrame frame =
      scene.labels->render(camera, scene.instances, label_options, scene.extras);
  PbrOptions full;
  full.samples_per_pixel = 16;
  PbrOptions adaptive = full;
  adaptive.adaptive_threshold = 1.f;  // every pixel off the silhouettes stops at the minimum
  adaptive.adaptive_min_samples = 2;
  const cv::Mat all = scene.pbr->render_linear(
      camera, scene.instances, scene.extras, scene.materials, scene.lighting, full, 3, &frame.hits);
  const cv::Mat few =
      scene.pbr->render_linear(camera, scene.instances, scene.extras, scene.materials,
                               scene.lighting, adaptive, 3, &frame.hits);
  int silhouette = 0, other = 0, other_differs = 0;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const RayHit& c = frame.hits[static_cast<size_t>(v) * camera.width + u];
      bool edge = false;
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          const int nu = u + du, nv = v + dv;
          if (nu < 0 || nv < 0 || nu >= camera.width || nv >= camera.height) continue;
          const RayHit& n = frame.hits[static_cast<size_t>(nv) * camera.width + nu];
          edge = edge || n.instance != c.instance ||
                 (c.hit() &&
                  std::abs(c.depth_mm - n.depth_mm) > 0.03f * std::min(c.depth_mm, n.depth_mm));
        }
      }
      const bool same = all.at<cv::Vec3f>(v, u) == few.at<cv::Vec3f>(v, u);
      if (edge) {
        ++silhouette;
        EXPECT_TRUE(same) << "silhouette pixel (" << u << ", " << v << ")";
      } else {
        ++other;
        other_differs += same ? 0 : 1;
      }
    }
  }
  EXPECT_GT(silhouette, 20);
  EXPECT_GT(other_differs, other / 2) << "pixels off the silhouettes stopped early";
}

}  // namespace
}  // namespace rdpn
