// The PBR renderer against closed forms (a Lambertian plane under a point light, an area light
// and a uniform environment; a slanted plane made by a non-uniform scale), shadows, consistency
// with the label pass, determinism across thread counts, and convergence with samples per pixel.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "render/appearance/materials.h"
#include "render/appearance/pbr_renderer.h"
#include "render/appearance/procedural_texture.h"
#include "render/util/error.h"
#include "tests/render/test_meshes.h"
#include "tests/render/test_paths.h"

namespace rdpn {
namespace {

// A 160 x 120 camera with LM-O's field of view.
Intrinsics small_camera() {
  Intrinsics camera;
  camera.fx = camera.fy = 143.0;
  camera.cx = 79.5;
  camera.cy = 59.5;
  camera.width = 160;
  camera.height = 120;
  return camera;
}

Material lambert(float albedo) {
  Material m;
  m.albedo = AlbedoSource::kConstant;
  m.base_color = Eigen::Vector3f::Constant(albedo);
  m.specular = 0;
  m.metallic = 0;
  return m;
}

Eigen::Vector3f radiance_at(const cv::Mat& linear, int u, int v) {
  const cv::Vec3f& px = linear.at<cv::Vec3f>(v, u);
  return {px[0], px[1], px[2]};
}

// A plane facing the camera at z = 800 mm (model 1: a large quad).
struct PlaneScene {
  ObjectDb db;
  std::unique_ptr<LabelRenderer> labels;
  std::unique_ptr<PbrRenderer> pbr;
  std::vector<GtInstance> instances;
  PlaneScene() {
    db.add(test::make_model(1, test::make_quad(-3000, -3000, 3000, 3000), 4));
    db.add(test::make_model(2, test::make_box(40, 40, 40), 4));
    labels = std::make_unique<LabelRenderer>(db);
    pbr = std::make_unique<PbrRenderer>(*labels);
    GtInstance plane{1, {}};
    plane.cam_from_obj.t_mm = {0, 0, 800};
    instances = {plane};
  }
};

TEST(PbrRenderer, LambertPlaneUnderPointLightMatchesClosedForm) {
  PlaneScene scene;
  const Intrinsics camera = small_camera();
  Lighting lighting;
  lighting.environment.setZero();
  PointLight light;
  light.position_cam_mm = {200, -300, 300};
  light.intensity = 2.f;
  light.color = {1.f, 0.5f, 0.25f};
  lighting.point_lights = {light};
  PbrOptions options;
  options.samples_per_pixel = 1;
  const float albedo = 0.6f;
  const cv::Mat linear = scene.pbr->render_linear(camera, scene.instances, {}, {lambert(albedo)},
                                                  lighting, options, 7);
  double worst = 0;
  for (int v = 0; v < camera.height; v += 7) {
    for (int u = 0; u < camera.width; u += 7) {
      const Eigen::Vector3d p = camera.back_project(u, v, 800);
      const Eigen::Vector3d to_light = light.position_cam_mm - p;
      const double d_m = to_light.norm() / 1000;
      const double cosine = -to_light.normalized().z();  // normal (0, 0, -1) faces the camera
      const double expected = albedo / M_PI * light.intensity * cosine / (d_m * d_m);
      const Eigen::Vector3f got = radiance_at(linear, u, v);
      for (int c = 0; c < 3; ++c) {
        const double rel = std::abs(got(c) / light.color(c) - expected) / expected;
        worst = std::max(worst, rel);
      }
    }
  }
  EXPECT_LT(worst, 1e-3) << "relative error of the pixel radiance";
}

// Form factor from a point to a parallel rectangle with one corner above it (sides a, b at
// height h); radiance reflected by a Lambertian surface of albedo rho under a rectangle of
// radiance L: rho * L * sum of the form factors of the four corner rectangles.
double corner_form_factor(double a, double b, double h) {
  const double x = a / h, y = b / h;
  return (x / std::sqrt(1 + x * x) * std::atan(y / std::sqrt(1 + x * x)) +
          y / std::sqrt(1 + y * y) * std::atan(x / std::sqrt(1 + y * y))) /
         (2 * M_PI);
}

TEST(PbrRenderer, AreaLightAndEnvironmentMatchClosedForm) {
  PlaneScene scene;
  const Intrinsics camera = small_camera();
  // A 400 x 300 mm emitter 500 mm in front of the plane, facing it (+z), centred on the optical
  // axis: the plane point on the axis sees it symmetrically.
  Lighting lighting;
  lighting.environment = {0.1f, 0.2f, 0.3f};
  lighting.area_lights = {
      AreaLight::facing({0, 0, 300}, {0, 0, 1}, 400, 300, Eigen::Vector3f(2.f, 2.f, 2.f))};
  PbrOptions options;
  options.samples_per_pixel = 16;
  options.area_light_samples = 16;
  const float albedo = 0.5f;
  const cv::Mat linear = scene.pbr->render_linear(camera, scene.instances, {}, {lambert(albedo)},
                                                  lighting, options, 11);
  // Pixel (79.5, 59.5) is the axis; the 4 pixels around it are within 0.5 px (3 mm) of it.
  const double h = 500;
  const double form = 4 * corner_form_factor(200, 150, h);
  for (int c = 0; c < 3; ++c) {
    const double expected = albedo * 2.0 * form + albedo * lighting.environment(c);
    double mean = 0;
    for (int v : {59, 60}) {
      for (int u : {79, 80}) mean += radiance_at(linear, u, v)(c) / 4;
    }
    EXPECT_NEAR(mean, expected, 0.01 * expected) << "channel " << c;
  }
  // The environment alone: albedo * environment everywhere.
  Lighting ambient_only;
  ambient_only.environment = {0.1f, 0.2f, 0.3f};
  const cv::Mat ambient = scene.pbr->render_linear(camera, scene.instances, {}, {lambert(albedo)},
                                                   ambient_only, options, 11);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(radiance_at(ambient, 10, 100)(c), albedo * ambient_only.environment(c), 1e-6);
  }
}

TEST(PbrRenderer, ScaledExtraUsesInverseTransposeNormals) {
  ObjectDb db;
  db.add(test::make_model(1, test::make_box(10, 10, 10), 4));
  LabelRenderer labels(db);
  // A unit slanted quad: z = -x, x, y in [-1, 1]; object normal (1, 0, 1) / sqrt 2.
  TriangleMesh slanted;
  for (float y : {-1.f, 1.f}) {
    for (float x : {-1.f, 1.f}) slanted.vertices_mm.emplace_back(x, y, -x);
  }
  slanted.faces = {{0, 1, 3}, {0, 3, 2}};
  const int handle = labels.add_extra_mesh(slanted);
  PbrRenderer pbr(labels);
  // Scaled to 3000 x 3000 x 1000: the surface is Z = -X / 3, normal (1/3, 0, 1) normalised,
  // which the object normal transformed by R * scale^-1 gives, and R * scale would not.
  ExtraInstance extra;
  extra.mesh = handle;
  extra.cam_from_obj.t_mm = {0, 0, 800};
  extra.scale = {3000, 3000, 1000};
  Lighting lighting;
  lighting.environment.setZero();
  PointLight light;
  light.position_cam_mm = {100, 50, 0};
  lighting.point_lights = {light};
  PbrOptions options;
  options.samples_per_pixel = 1;
  const Intrinsics camera = small_camera();
  const std::vector<GtInstance> none;
  const cv::Mat linear =
      pbr.render_linear(camera, none, {extra}, {lambert(1.f)}, lighting, options, 1);
  const Eigen::Vector3d normal = Eigen::Vector3d(1.0 / 3, 0, 1).normalized();
  double worst = 0;
  int checked = 0;
  for (int v = 5; v < camera.height; v += 10) {
    for (int u = 5; u < camera.width; u += 10) {
      // Ray z = 1 meets X / 3 + Z = 800 / 1 at depth z: (x/3 + 1) z = 800 (plane through t).
      const Eigen::Vector3d ray = camera.ray_direction_z1(u, v);
      const double z = 800 / (ray.x() / 3 + 1);
      const Eigen::Vector3d p = ray * z;
      const Eigen::Vector3d to_light = light.position_cam_mm - p;
      // The side facing the camera: -normal (normal points away from the camera).
      const double cosine = to_light.normalized().dot(-normal);
      if (cosine <= 0.05) continue;
      const double d_m = to_light.norm() / 1000;
      const double expected = 1.0 / M_PI * cosine / (d_m * d_m);
      worst = std::max(worst, std::abs(radiance_at(linear, u, v)(0) - expected) / expected);
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
  EXPECT_LT(worst, 2e-3);
}

TEST(PbrRenderer, OccluderCastsShadowThatEqualsAmbientOnly) {
  PlaneScene scene;
  const Intrinsics camera = small_camera();
  // The light at (300, 0, 200); a 40 mm cube halfway to the plane point on the optical axis,
  // off the camera's line of sight to that point.
  GtInstance cube{2, {}};
  cube.cam_from_obj.t_mm = {150, 0, 500};
  std::vector<GtInstance> instances = scene.instances;
  instances.push_back(cube);
  Lighting lighting;
  lighting.environment = {0.05f, 0.05f, 0.05f};
  PointLight light;
  light.position_cam_mm = {300, 0, 200};
  lighting.point_lights = {light};
  PbrOptions options;
  options.samples_per_pixel = 4;
  const float albedo = 0.7f;
  const std::vector<Material> materials = {lambert(albedo), lambert(0.3f)};
  const cv::Mat linear =
      scene.pbr->render_linear(camera, instances, {}, materials, lighting, options, 3);
  // The axis pixel (the cube hides a neighbourhood around it from the light).
  const Eigen::Vector3f shadowed = radiance_at(linear, 80, 60);
  const Eigen::Vector3f lit = radiance_at(linear, 80, 100);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(shadowed(c), albedo * lighting.environment(c), 1e-6) << "ambient only";
    EXPECT_GT(lit(c), 5 * shadowed(c));
  }
  // Without shadow rays, the same pixel is lit.
  options.shadows = false;
  const cv::Mat unshadowed =
      scene.pbr->render_linear(camera, instances, {}, materials, lighting, options, 3);
  EXPECT_GT(radiance_at(unshadowed, 80, 60)(0), 5 * shadowed(0));
}

// A scene with everything: two textured / coloured objects, a procedural floor, both light types.
struct RichScene {
  ObjectDb db;
  std::unique_ptr<LabelRenderer> labels;
  std::unique_ptr<PbrRenderer> pbr;
  std::vector<GtInstance> instances;
  std::vector<ExtraInstance> extras;
  std::vector<Material> materials;
  Lighting lighting;
  RichScene() {
    TriangleMesh sphere = test::make_uv_sphere(60, 48, 24);
    sphere.colors.assign(sphere.vertices_mm.size(), Eigen::Vector3f(0.8f, 0.3f, 0.2f));
    for (size_t i = 0; i < sphere.vertices_mm.size(); ++i) {
      sphere.normals.push_back(sphere.vertices_mm[i].normalized());
    }
    db.add(test::make_model(1, sphere, 8));
    db.add(test::make_model(2, test::make_box(80, 50, 60), 8));
    labels = std::make_unique<LabelRenderer>(db);
    const int floor = labels->add_extra_mesh(test::make_quad(-0.5f, -0.5f, 0.5f, 0.5f, 2));
    pbr = std::make_unique<PbrRenderer>(*labels);
    GtInstance a{1, {}}, b{2, {}};
    a.cam_from_obj.t_mm = {-60, 0, 700};
    b.cam_from_obj.R = Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, 1, 0).normalized()).matrix();
    b.cam_from_obj.t_mm = {70, 20, 650};
    instances = {a, b};
    ExtraInstance plane;
    plane.mesh = floor;
    plane.cam_from_obj.t_mm = {0, 0, 780};
    plane.cam_from_obj.R = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).matrix();
    plane.scale = {2000, 2000, 1};
    extras = {plane};
    Rng rng(5, 0);
    materials = {sample_object_material(rng), sample_object_material(rng),
                 sample_surface_material(rng)};
    materials[2].albedo = AlbedoSource::kProcedural;
    lighting.environment = {0.1f, 0.1f, 0.12f};
    PointLight point;
    point.position_cam_mm = {-300, -400, 200};
    point.intensity = 0.6f;
    lighting.point_lights = {point};
    lighting.area_lights = {AreaLight::facing({100, -600, 400}, {0, 1, 0.3}, 300, 300,
                                              Eigen::Vector3f(3.f, 3.f, 2.8f))};
  }
};

TEST(PbrRenderer, SameSeedGivesIdenticalBytesWithOneAndTwoThreads) {
  RichScene scene;
  const Intrinsics camera = small_camera();
  PbrOptions options;
  options.samples_per_pixel = 4;
  options.indirect_bounce = true;
  cv::Mat one, two, again, other;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = scene.pbr->render(camera, scene.instances, scene.extras, scene.materials, scene.lighting,
                            options, 42);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = scene.pbr->render(camera, scene.instances, scene.extras, scene.materials, scene.lighting,
                            options, 42);
    again = scene.pbr->render(camera, scene.instances, scene.extras, scene.materials,
                              scene.lighting, options, 42);
    other = scene.pbr->render(camera, scene.instances, scene.extras, scene.materials,
                              scene.lighting, options, 43);
  }
  ASSERT_EQ(one.type(), CV_8UC3);
  EXPECT_EQ(cv::norm(one, two, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(two, again, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(two, other, cv::NORM_L1), 0.0) << "the seed changes the jitter";
}

TEST(PbrRenderer, SampleZeroIsTheLabelPassRay) {
  RichScene scene;
  const Intrinsics camera = small_camera();
  LabelPassOptions label_options;
  label_options.amodal = false;
  const RenderedFrame frame =
      scene.labels->render(camera, scene.instances, label_options, scene.extras);
  PbrOptions options;
  options.samples_per_pixel = 1;
  const cv::Mat traced = scene.pbr->render_linear(camera, scene.instances, scene.extras,
                                                  scene.materials, scene.lighting, options, 9);
  const cv::Mat reused =
      scene.pbr->render_linear(camera, scene.instances, scene.extras, scene.materials,
                               scene.lighting, options, 9, &frame.hits);
  EXPECT_EQ(cv::norm(traced, reused, cv::NORM_INF), 0.0);
  // Background pixels in the labels are background in the image, hit pixels are lit.
  for (size_t i = 0; i < frame.hits.size(); ++i) {
    const int u = static_cast<int>(i % camera.width), v = static_cast<int>(i / camera.width);
    if (!frame.hits[i].hit()) {
      EXPECT_EQ(radiance_at(traced, u, v), scene.lighting.environment);
    }
  }
}

TEST(PbrRenderer, NoiseFallsWithSamplesPerPixel) {
  RichScene scene;
  const Intrinsics camera = small_camera();
  PbrOptions options;
  options.indirect_bounce = true;
  // Variance over seeds of every pixel, averaged over the image.
  auto mean_variance = [&](int spp) {
    options.samples_per_pixel = spp;
    constexpr int kSeeds = 4;
    std::vector<cv::Mat> images;
    for (int seed = 0; seed < kSeeds; ++seed) {
      images.push_back(scene.pbr->render_linear(camera, scene.instances, scene.extras,
                                                scene.materials, scene.lighting, options,
                                                100 + seed));
    }
    double total = 0;
    for (int v = 0; v < camera.height; ++v) {
      for (int u = 0; u < camera.width; ++u) {
        for (int c = 0; c < 3; ++c) {
          double mean = 0, sq = 0;
          for (const cv::Mat& image : images) {
            const double x = image.at<cv::Vec3f>(v, u)[c];
            mean += x;
            sq += x * x;
          }
          mean /= kSeeds;
          total += sq / kSeeds - mean * mean;
        }
      }
    }
    return total / (3.0 * camera.width * camera.height);
  };
  const double v2 = mean_variance(2), v8 = mean_variance(8), v32 = mean_variance(32);
  // Monte Carlo: variance ~ 1 / N (stratification does better).
  EXPECT_GT(v2, 0.0);
  EXPECT_LT(v8, v2 / 2.5) << v2 << " " << v8;
  EXPECT_LT(v32, v8 / 2.5) << v8 << " " << v32;
}

TEST(PbrRenderer, GgxHighlightAtNormalIncidenceMatchesClosedForm) {
  PlaneScene scene;
  const Intrinsics camera = small_camera();
  Lighting lighting;
  lighting.environment.setZero();
  PointLight light;  // at the camera: light, view and normal all aligned on the axis
  light.position_cam_mm = {0, 0, 0};
  lighting.point_lights = {light};
  PbrOptions options;
  options.samples_per_pixel = 1;
  Material m = lambert(0.5f);
  m.specular = 0.5f;   // F0 = 0.04
  m.roughness = 0.5f;  // alpha = 0.25
  const cv::Mat linear =
      scene.pbr->render_linear(camera, scene.instances, {}, {m}, lighting, options, 1);
  // f = rho / pi + D V F with D = 1 / (pi alpha^2), V = 1 / 4, F = F0 at normal incidence.
  const double alpha = 0.25, f0 = 0.04;
  const double brdf = 0.5 / M_PI + f0 / (4 * M_PI * alpha * alpha);
  const double expected = brdf * light.intensity / (0.8 * 0.8);
  EXPECT_NEAR(radiance_at(linear, 79, 59)(0), expected, 5e-3 * expected);
  // A metal reflects its base colour and has no diffuse part; under a uniform environment no
  // surface reflects more than the environment (energy conservation).
  Material metal = m;
  metal.metallic = 1.f;
  metal.base_color = {1.f, 0.8f, 0.3f};
  Lighting furnace;
  furnace.environment = {1.f, 1.f, 1.f};
  for (float roughness : {0.1f, 0.5f, 1.f}) {
    metal.roughness = roughness;
    const cv::Mat lit =
        scene.pbr->render_linear(camera, scene.instances, {}, {metal}, furnace, options, 1);
    const Eigen::Vector3f c = radiance_at(lit, 79, 59);
    EXPECT_LE(c.maxCoeff(), 1.f) << "roughness " << roughness;
    // Single-scattering GGX loses energy when rough (about half at alpha = 1).
    EXPECT_GT(c(0), 0.4f) << "roughness " << roughness;
    EXPECT_GT(c(0), c(2)) << "metal tinted by its base colour";
  }
}

TEST(PbrRenderer, MeshTextureAndVertexColoursAreLinearised) {
  const auto dir = test::fresh_temp_dir();
  // Texture: left half red (255, 0, 0), right half display grey 128.
  cv::Mat image(4, 8, CV_8UC3, cv::Scalar(128, 128, 128));
  image.colRange(0, 4).setTo(cv::Scalar(0, 0, 255));
  ASSERT_TRUE(cv::imwrite((dir / "texture.png").string(), image));
  TriangleMesh textured = test::make_quad(-500, -500, 500, 500, 1);
  for (const Eigen::Vector3f& p : textured.vertices_mm) {
    textured.uvs.emplace_back((p.x() + 500) / 1000, (p.y() + 500) / 1000);
  }
  textured.texture = dir / "texture.png";
  TriangleMesh coloured = test::make_quad(-500, -500, 500, 500, 1);
  coloured.colors.assign(coloured.vertices_mm.size(), Eigen::Vector3f(0.5f, 0.25f, 1.f));
  ObjectDb db;
  db.add(test::make_model(1, textured, 4));
  db.add(test::make_model(2, coloured, 4));
  LabelRenderer labels(db);
  PbrRenderer pbr(labels);
  const Intrinsics camera = small_camera();
  Lighting ambient;
  ambient.environment = {1.f, 1.f, 1.f};
  PbrOptions options;
  options.samples_per_pixel = 1;
  GtInstance quad{1, {}};
  quad.cam_from_obj.t_mm = {0, 0, 600};
  Material own;  // kMesh, no specular: radiance = albedo
  own.specular = 0;
  const cv::Mat t = pbr.render_linear(camera, {quad}, {}, {own}, ambient, options, 1);
  // The image's u runs with object x; the left texture half is object x < 0.
  EXPECT_TRUE(radiance_at(t, 30, 60).isApprox(Eigen::Vector3f(1, 0, 0), 1e-5f));
  EXPECT_NEAR(radiance_at(t, 130, 60)(1), srgb_to_linear(128.f / 255.f), 1e-5);
  quad.obj_id = 2;
  const cv::Mat c = pbr.render_linear(camera, {quad}, {}, {own}, ambient, options, 1);
  EXPECT_NEAR(radiance_at(c, 80, 60)(0), srgb_to_linear(0.5f), 1e-5);
  EXPECT_NEAR(radiance_at(c, 80, 60)(1), srgb_to_linear(0.25f), 1e-5);
  EXPECT_NEAR(radiance_at(c, 80, 60)(2), 1.f, 1e-5);
  // A missing texture file is an input error naming it.
  TriangleMesh broken = textured;
  broken.texture = dir / "missing.png";
  ObjectDb broken_db;
  broken_db.add(test::make_model(1, broken, 4));
  LabelRenderer broken_labels(broken_db);
  PbrRenderer broken_pbr(broken_labels);
  quad.obj_id = 1;
  EXPECT_THROW(broken_pbr.render(camera, {quad}, {}, {own}, ambient, options, 1), Error);
}

TEST(PbrRenderer, AdaptiveSamplingIsDeterministicAndCloseToFullSampling) {
  RichScene scene;
  const Intrinsics camera = small_camera();
  PbrOptions full;
  full.samples_per_pixel = 32;
  PbrOptions adaptive = full;
  adaptive.adaptive_threshold = 0.01f;
  cv::Mat one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = scene.pbr->render(camera, scene.instances, scene.extras, scene.materials, scene.lighting,
                            adaptive, 4);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = scene.pbr->render(camera, scene.instances, scene.extras, scene.materials, scene.lighting,
                            adaptive, 4);
  }
  EXPECT_EQ(cv::norm(one, two, cv::NORM_INF), 0.0);
  const cv::Mat reference = scene.pbr->render(camera, scene.instances, scene.extras,
                                              scene.materials, scene.lighting, full, 4);
  // Mean absolute difference in 8-bit levels: the threshold is 0.01 of the display range.
  const double mean_abs = cv::norm(one, reference, cv::NORM_L1) / (one.total() * 3.0);
  EXPECT_LT(mean_abs, 1.5);
  EXPECT_GT(cv::norm(one, reference, cv::NORM_L1), 0.0) << "some pixels stopped early";
}

TEST(PbrRenderer, ToneMapEncodesSrgb) {
  cv::Mat linear(1, 4, CV_32FC3);
  linear.at<cv::Vec3f>(0, 0) = {0.f, 0.f, 0.f};
  linear.at<cv::Vec3f>(0, 1) = {1.f, 0.5f, 0.f};
  linear.at<cv::Vec3f>(0, 2) = {4.f, 4.f, 4.f};
  linear.at<cv::Vec3f>(0, 3) = {std::nanf(""), -1.f, 0.2159f};
  const cv::Mat bgr = tone_map_to_bgr(linear, 1.f, ToneMap::kClamp);
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 1), cv::Vec3b(0, 188, 255));  // BGR; sRGB(0.5) = 0.7354
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 2), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 3), cv::Vec3b(128, 0, 0));  // sRGB(0.2159) = 128.0 / 255
  const cv::Mat aces = tone_map_to_bgr(linear, 1.f, ToneMap::kAces);
  EXPECT_LT(aces.at<cv::Vec3b>(0, 1)[2], 255);  // filmic shoulder: 1.0 is not white
}

TEST(PbrMaterials, TextureImageIsLinearBilinearAndWraps) {
  cv::Mat bgr(2, 2, CV_8UC3);
  bgr.at<cv::Vec3b>(0, 0) = {0, 0, 255};      // top-left red
  bgr.at<cv::Vec3b>(0, 1) = {0, 255, 0};      // top-right green
  bgr.at<cv::Vec3b>(1, 0) = {255, 0, 0};      // bottom-left blue
  bgr.at<cv::Vec3b>(1, 1) = {128, 128, 128};  // bottom-right grey
  const auto texture = TextureImage::from_bgr8(bgr);
  // Texel centres: s = 0.25 / 0.75, t = 0.75 (top row) / 0.25 (bottom row).
  EXPECT_TRUE(texture->sample(0.25f, 0.75f).isApprox(Eigen::Vector3f(1, 0, 0)));
  EXPECT_TRUE(texture->sample(0.75f, 0.75f).isApprox(Eigen::Vector3f(0, 1, 0)));
  EXPECT_TRUE(texture->sample(0.25f, 0.25f).isApprox(Eigen::Vector3f(0, 0, 1)));
  EXPECT_NEAR(texture->sample(0.75f, 0.25f).x(), srgb_to_linear(128.f / 255.f), 1e-6);
  // Halfway between red and green: the linear average.
  EXPECT_TRUE(texture->sample(0.5f, 0.75f).isApprox(Eigen::Vector3f(0.5f, 0.5f, 0)));
  // Wrap-around: s + 1 is the same point.
  EXPECT_TRUE(texture->sample(1.25f, 0.75f).isApprox(texture->sample(0.25f, 0.75f)));
  EXPECT_NEAR(srgb_to_linear(linear_to_srgb(0.3f)), 0.3f, 1e-6);
}

TEST(PbrMaterials, SamplingIsDeterministicAndWithinRanges) {
  MaterialRanges ranges;
  for (uint64_t seed = 0; seed < 50; ++seed) {
    Rng a(seed, 1), b(seed, 1);
    const Material m = sample_object_material(a, ranges);
    const Material same = sample_object_material(b, ranges);
    EXPECT_EQ(m.roughness, same.roughness);
    EXPECT_EQ(m.albedo, AlbedoSource::kMesh);
    EXPECT_GE(m.roughness, ranges.roughness_lo);
    EXPECT_LE(m.roughness, ranges.roughness_hi);
    EXPECT_GE(m.metallic, ranges.metallic_lo);
    EXPECT_LE(m.metallic, ranges.metallic_hi);
    const Material s = sample_surface_material(a, ranges);
    EXPECT_EQ(s.albedo, AlbedoSource::kProcedural);
    EXPECT_GE(s.procedural.scale_mm, ranges.scale_lo_mm * 0.999f);
    EXPECT_LE(s.procedural.scale_mm, ranges.scale_hi_mm * 1.001f);
  }
  // With images and probability 1, a user image is always chosen.
  cv::Mat grey(4, 4, CV_8UC3, cv::Scalar(90, 90, 90));
  ranges.image_probability = 1.f;
  Rng rng(3, 3);
  const Material s = sample_surface_material(rng, ranges, {TextureImage::from_bgr8(grey)});
  EXPECT_EQ(s.albedo, AlbedoSource::kImage);
  ASSERT_TRUE(s.image);
}

TEST(PbrMaterials, ProceduralTexturesAreDeterministicAndBounded) {
  for (int pattern = 0; pattern < kProceduralPatternCount; ++pattern) {
    ProceduralTexture texture;
    texture.pattern = static_cast<ProceduralPattern>(pattern);
    texture.color_a = {0.8f, 0.7f, 0.6f};
    texture.color_b = {0.1f, 0.2f, 0.3f};
    texture.scale_mm = 50;
    texture.seed = 17;
    EXPECT_EQ(parse_pattern(pattern_name(texture.pattern), "test"), texture.pattern);
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f), hi = -lo;
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector3f p(static_cast<float>(i % 50) * 7.3f - 180.f,
                              static_cast<float>(i / 50) * 5.1f - 100.f, 3.f * i - 3000.f);
      const Eigen::Vector3f c = evaluate(texture, p);
      EXPECT_EQ(c, evaluate(texture, p));
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
    EXPECT_GE(lo.minCoeff(), 0.f) << pattern_name(texture.pattern);
    EXPECT_LE(hi.maxCoeff(), 1.f) << pattern_name(texture.pattern);
    EXPECT_GT((hi - lo).maxCoeff(), 0.05f) << pattern_name(texture.pattern) << " is not flat";
  }
  EXPECT_THROW(parse_pattern("plaid", "recipe.yaml"), Error);
}

}  // namespace
}  // namespace rdpn
