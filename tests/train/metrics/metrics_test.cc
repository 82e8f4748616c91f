// Evaluation metrics (train/metrics): pose errors, symmetries, VSD and the accuracy scores,
// against hand-computed values.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <random>

#include "render/raycast/label_renderer.h"
#include "render/util/error.h"
#include "tests/render/test_meshes.h"
#include "tests/render/test_paths.h"
#include "train/metrics/accuracy.h"
#include "train/metrics/pose_error.h"
#include "train/metrics/symmetry.h"
#include "train/metrics/vsd.h"

namespace rdpn::metrics {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Eigen::Matrix3d rotation(double angle_rad, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
}

Pose random_pose(std::mt19937& rng) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> lateral(-100, 100), depth(300, 1000);
  const Eigen::Quaterniond q =
      Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
  return {q.toRotationMatrix(), Eigen::Vector3d(lateral(rng), lateral(rng), depth(rng))};
}

/// A pose near `pose`: a rotation of up to ~0.1 rad and a shift of up to ~10 mm.
Pose perturbed(const Pose& pose, std::mt19937& rng) {
  std::uniform_real_distribution<double> small(-1, 1);
  const Eigen::Vector3d axis(small(rng), small(rng), small(rng));
  return {rotation(0.1 * small(rng), axis) * pose.R,
          pose.t_mm + 10 * Eigen::Vector3d(small(rng), small(rng), small(rng))};
}

ModelPoints box_points() {
  return ModelPoints::from_mesh(test::make_box(100, 60, 40, 4));
}
ModelPoints sphere_points(const Eigen::Vector3f& centre = Eigen::Vector3f::Zero()) {
  TriangleMesh mesh = test::make_uv_sphere(50, 64, 32);
  for (auto& v : mesh.vertices_mm) v += centre;
  return ModelPoints::from_mesh(mesh);
}

ModelInfo info_with(nlohmann::json discrete, nlohmann::json continuous) {
  ModelInfo info;
  info.diameter_mm = 100;
  read_symmetries_json({{"symmetries_discrete", std::move(discrete)},
                        {"symmetries_continuous", std::move(continuous)}},
                       "test", info.symmetries);
  return info;
}

const nlohmann::json kRz180 = {-1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

nlohmann::json continuous_z(const Eigen::Vector3d& offset = Eigen::Vector3d::Zero()) {
  return nlohmann::json::array(
      {{{"axis", {0, 0, 1}}, {"offset", {offset.x(), offset.y(), offset.z()}}}});
}

/// bop_toolkit's mssd / mspd as they are written: a plain double loop.
double mssd_plain(const ModelPoints& model, const Pose& est, const Pose& gt,
                  const std::vector<Pose>& symmetries) {
  double best = kInf;
  for (const Pose& s : symmetries) {
    double worst = 0;
    for (const auto& x : model.points()) {
      worst = std::max(worst, (est.apply(x) - (gt * s).apply(x)).norm());
    }
    best = std::min(best, worst);
  }
  return best;
}

double mspd_plain(const ModelPoints& model, const Pose& est, const Pose& gt,
                  const std::vector<Pose>& symmetries, const Intrinsics& k) {
  double best = kInf;
  for (const Pose& s : symmetries) {
    double worst = 0;
    for (const auto& x : model.points()) {
      worst = std::max(worst, (k.project(est.apply(x)) - k.project((gt * s).apply(x))).norm());
    }
    best = std::min(best, worst);
  }
  return best;
}

Intrinsics camera(double f, double cx, double cy, int width, int height) {
  Intrinsics k;
  k.fx = k.fy = f;
  k.cx = cx;
  k.cy = cy;
  k.width = width;
  k.height = height;
  return k;
}

// ---------------------------------------------------------------------------------------------
// Pose errors

TEST(MetricsPoseError, TranslationOffsetGivesTheOffset) {
  std::mt19937 rng(1);
  const ModelPoints model = box_points();
  const Pose gt = random_pose(rng);
  const Eigen::Vector3d offset(3, -4, 12);  // |offset| = 13
  const Pose est{gt.R, gt.t_mm + offset};
  EXPECT_DOUBLE_EQ(model.add(est, gt), 13.0);
  EXPECT_LE(model.adds(est, gt), 13.0 + 1e-12);
  EXPECT_GT(model.adds(est, gt), 0.0);
  EXPECT_DOUBLE_EQ(model.mssd(est, gt, {Pose{}}), 13.0);
  EXPECT_NEAR(rotation_error_deg(est.R, gt.R), 0.0, 1e-5);
  EXPECT_DOUBLE_EQ(rotation_error_deg(Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity()),
                   0.0);
  EXPECT_DOUBLE_EQ(translation_error_mm(est.t_mm, gt.t_mm), 13.0);
}

TEST(MetricsPoseError, MspdOfATranslationMatchesAHandProjection) {
  // Points at camera z 1000, 500 and 1500; a 10 mm shift along x moves their projections by
  // f 10 / z = 5, 10 and 3.33 px (f = 500): the maximum is 10 px.
  const ModelPoints model({{0, 0, 0}, {0, 0, -500}, {0, 0, 500}});
  const Intrinsics k = camera(500, 320, 240, 640, 480);
  const Pose gt{Eigen::Matrix3d::Identity(), {0, 0, 1000}};
  const Pose est{Eigen::Matrix3d::Identity(), {10, 0, 1000}};
  EXPECT_NEAR(model.mspd(est, gt, {Pose{}}, k), 10.0, 1e-9);
  EXPECT_DOUBLE_EQ(model.add(est, gt), 10.0);
  EXPECT_DOUBLE_EQ(model.mssd(est, gt, {Pose{}}), 10.0);
  EXPECT_NEAR(model.adds(est, gt), 10.0, 1e-9);  // the nearest point is the same one
}

TEST(MetricsPoseError, RotationErrorOfKnownRotations) {
  std::mt19937 rng(2);
  const Eigen::Matrix3d r = random_pose(rng).R;
  const Eigen::Vector3d axis(1, 2, -0.5);
  EXPECT_NEAR(rotation_error_deg(rotation(M_PI / 6, axis) * r, r), 30.0, 1e-9);
  EXPECT_NEAR(rotation_error_deg(r * rotation(M_PI / 2, axis), r), 90.0, 1e-9);
  // acos is ill-conditioned at -1 (as in bop_toolkit): ~1e-6 degrees of rounding there.
  EXPECT_NEAR(rotation_error_deg(r, rotation(M_PI, axis) * r), 180.0, 1e-5);
  EXPECT_NEAR(rotation_error_deg(r, rotation(-0.3, axis) * r), 0.3 * 180 / M_PI, 1e-9);
}

TEST(MetricsPoseError, DiscreteSymmetryOfABox) {
  // A 100 x 60 x 40 box turned by 180 degrees about z lands on itself (its vertex grid too).
  std::mt19937 rng(3);
  const ModelPoints model = box_points();
  const auto symmetries = symmetry_transforms(info_with({kRz180}, nlohmann::json::array()));
  ASSERT_EQ(symmetries.size(), 2u);
  const Pose gt = random_pose(rng);
  const Pose est = gt * Pose{rotation(M_PI, {0, 0, 1}), Eigen::Vector3d::Zero()};
  EXPECT_NEAR(model.adds(est, gt), 0.0, 1e-9);
  EXPECT_NEAR(model.mssd(est, gt, symmetries), 0.0, 1e-9);
  EXPECT_GT(model.add(est, gt), 30.0);
  EXPECT_GT(model.mssd(est, gt, {Pose{}}), 100.0);  // without the symmetry: about the diagonal
  const Intrinsics k = camera(572, 325, 242, 640, 480);
  EXPECT_NEAR(model.mspd(est, gt, symmetries, k), 0.0, 1e-6);
  EXPECT_GT(model.mspd(est, gt, {Pose{}}, k), 20.0);
}

TEST(MetricsPoseError, ContinuousSymmetryOfASphereAboutAnOffsetAxis) {
  // A UV sphere (64 slices) is symmetric about its pole axis z, here through centre c.
  std::mt19937 rng(4);
  const Eigen::Vector3f centre(10, -5, 3);
  const ModelPoints model = sphere_points(centre);
  const auto symmetries =
      symmetry_transforms(info_with(nlohmann::json::array(), continuous_z(centre.cast<double>())));
  ASSERT_EQ(symmetries.size(), 315u);
  const Pose gt = random_pose(rng);
  const Pose about_axis{rotation(0.7, {0, 0, 1}),
                        centre.cast<double>() - rotation(0.7, {0, 0, 1}) * centre.cast<double>()};
  const Pose est = gt * about_axis;
  // A step of 2 pi / 315 rad: the nearest one is <= 0.01 rad away, 0.5 mm at radius 50.
  EXPECT_LT(model.mssd(est, gt, symmetries), 0.5);
  // Vertices 2 pi 50 / 64 = 4.9 mm apart along the equator: the nearest is <= 2.5 mm away.
  EXPECT_LT(model.adds(est, gt), 2.5);
  EXPECT_GT(model.add(est, gt), 15.0);
  EXPECT_GT(model.mssd(est, gt, {Pose{}}), 34.0);  // 2 r sin(0.35) = 34.3 at the equator
}

TEST(MetricsPoseError, AddsByKdTreeEqualsBruteForce) {
  std::mt19937 rng(5);
  for (const ModelPoints& model : {box_points(), sphere_points()}) {
    for (int trial = 0; trial < 10; ++trial) {
      const Pose gt = random_pose(rng);
      for (const Pose& est : {random_pose(rng), perturbed(gt, rng)}) {
        const double brute = model.adds_brute_force(est, gt);
        EXPECT_NEAR(model.adds(est, gt), brute, 1e-9 * brute) << "trial " << trial;
      }
    }
  }
}

TEST(MetricsPoseError, MssdAndMspdEqualThePlainLoop) {
  std::mt19937 rng(6);
  const ModelPoints model = box_points();
  const auto symmetries = symmetry_transforms(info_with({kRz180}, continuous_z()), 0.1);
  ASSERT_EQ(symmetries.size(), 64u);
  const Intrinsics k = camera(572, 325, 242, 640, 480);
  for (int trial = 0; trial < 10; ++trial) {
    const Pose gt = random_pose(rng);
    const Pose est = trial % 2 ? random_pose(rng) : perturbed(gt, rng);
    const double mssd = mssd_plain(model, est, gt, symmetries);
    EXPECT_NEAR(model.mssd(est, gt, symmetries), mssd, 1e-9 * mssd) << "trial " << trial;
    const double mspd = mspd_plain(model, est, gt, symmetries, k);
    EXPECT_NEAR(model.mspd(est, gt, symmetries, k), mspd, 1e-9 * mspd) << "trial " << trial;
  }
}

TEST(MetricsPoseError, BadInput) {
  EXPECT_THROW(ModelPoints({}), Error);
  EXPECT_THROW(ModelPoints({{0, 0, 0}, {0, std::nan(""), 0}}), Error);
  EXPECT_THROW(ModelPoints::from_mesh(TriangleMesh{}), Error);
  const ModelPoints model = box_points();
  EXPECT_THROW(model.mssd(Pose{}, Pose{}, {}), InternalError);
  EXPECT_THROW(model.mspd(Pose{}, Pose{}, {}, camera(500, 0, 0, 10, 10)), InternalError);
}

TEST(MetricsPoseError, CopiesShareThePoints) {
  const ModelPoints model = box_points();
  const ModelPoints copy = model;  // NOLINT(performance-unnecessary-copy-initialization)
  EXPECT_EQ(&copy.points(), &model.points());
  EXPECT_EQ(copy.size(), 6u * 25u);
}

// ---------------------------------------------------------------------------------------------
// Symmetries

bool is_proper_rotation(const Eigen::Matrix3d& r) {
  return (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-12 &&
         std::abs(r.determinant() - 1) < 1e-12;
}

TEST(MetricsSymmetry, NoSymmetryGivesTheIdentity) {
  const ModelInfo info = info_with(nlohmann::json::array(), nlohmann::json::array());
  const auto symmetries = symmetry_transforms(info);
  ASSERT_EQ(symmetries.size(), 1u);
  EXPECT_TRUE(symmetries[0].R.isIdentity(0));
  EXPECT_TRUE(symmetries[0].t_mm.isZero(0));
  EXPECT_FALSE(is_symmetric(info));
  EXPECT_TRUE(is_symmetric(info_with({kRz180}, nlohmann::json::array())));
  EXPECT_TRUE(is_symmetric(info_with(nlohmann::json::array(), continuous_z())));
}

TEST(MetricsSymmetry, CountsAndProperRotations) {
  const nlohmann::json rx180 = {1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1};
  EXPECT_EQ(symmetry_transforms(info_with({kRz180, rx180}, nlohmann::json::array())).size(), 3u);
  // bop: ceil(pi / 0.01) = 315 steps per turn; ceil(pi / 0.1) = 32.
  EXPECT_EQ(symmetry_transforms(info_with(nlohmann::json::array(), continuous_z())).size(), 315u);
  EXPECT_EQ(symmetry_transforms(info_with({rx180}, continuous_z()), 0.1).size(), 64u);
  const auto all = symmetry_transforms(info_with({rx180}, continuous_z()));
  ASSERT_EQ(all.size(), 630u);
  EXPECT_TRUE(all[0].R.isIdentity(0));
  for (const Pose& s : all) EXPECT_TRUE(is_proper_rotation(s.R));
  EXPECT_THROW(symmetry_transforms(info_with(nlohmann::json::array(), continuous_z()), 0.0),
               InternalError);
}

TEST(MetricsSymmetry, ContinuousStepsAboutTheAxisThroughTheOffset) {
  const Eigen::Vector3d offset(5, -7, 2), axis = Eigen::Vector3d(1, 1, 0).normalized();
  const nlohmann::json continuous = nlohmann::json::array(
      {{{"axis", {2, 2, 0}}, {"offset", {offset.x(), offset.y(), offset.z()}}}});
  const auto steps = symmetry_transforms(info_with(nlohmann::json::array(), continuous));
  ASSERT_EQ(steps.size(), 315u);
  for (size_t i = 0; i < steps.size(); ++i) {
    // Points on the axis stay; the angle grows by 2 pi / 315 per step.
    for (double s : {-30.0, 0.0, 45.0}) {
      const Eigen::Vector3d on_axis = offset + s * axis;
      EXPECT_LT((steps[i].apply(on_axis) - on_axis).norm(), 1e-9);
    }
    const Eigen::AngleAxisd angle_axis(steps[i].R);
    const double expected = 2 * M_PI * static_cast<double>(i) / 315;
    const double signed_angle =
        angle_axis.axis().dot(axis) < 0 ? -angle_axis.angle() : angle_axis.angle();
    EXPECT_NEAR(std::remainder(signed_angle - expected, 2 * M_PI), 0.0, 1e-9) << "step " << i;
  }
  // bop's contract: a step moves a point at distance r from the axis by <= 0.02 r.
  const Eigen::Vector3d off_axis = offset + 40 * Eigen::Vector3d(0, 0, 1);
  EXPECT_LE((steps[1].apply(off_axis) - off_axis).norm(), 0.02 * 40);
}

TEST(MetricsSymmetry, DiscreteOnesAreKeptAndCombinedAsBop) {
  // A discrete symmetry with a translation: Rz(180) about the line x = 10, y = 0.
  const nlohmann::json shifted = {-1, 0, 0, 20, 0, -1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  const auto all = symmetry_transforms(info_with({shifted}, continuous_z()), 0.1);
  ASSERT_EQ(all.size(), 64u);
  const Pose d{rotation(M_PI, {0, 0, 1}), {20, 0, 0}};
  EXPECT_TRUE(all[32].R.isApprox(d.R, 1e-12));
  EXPECT_TRUE(all[32].t_mm.isApprox(d.t_mm, 1e-12));
  // Element 32 + i is C_i * D with C_i = all[i].
  for (int i = 0; i < 32; ++i) {
    const Pose expected = all[i] * d;
    EXPECT_LT((all[32 + i].R - expected.R).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((all[32 + i].t_mm - expected.t_mm).norm(), 1e-12);
  }
}

// Malformed entries are rejected where models_info.json is read (info_with reads them).
TEST(MetricsSymmetry, MalformedEntriesThrow) {
  const auto empty = nlohmann::json::array();
  EXPECT_THROW(symmetry_transforms(info_with({{1, 0, 0}}, empty)), Error);
  const nlohmann::json scaled = {2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1};
  EXPECT_THROW(symmetry_transforms(info_with({scaled}, empty)), Error);
  const nlohmann::json mirror = {-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_THROW(symmetry_transforms(info_with({mirror}, empty)), Error);
  const nlohmann::json zero_axis = {{{"axis", {0, 0, 0}}, {"offset", {0, 0, 0}}}};
  EXPECT_THROW(symmetry_transforms(info_with(empty, zero_axis)), Error);
  const nlohmann::json no_offset = {{{"axis", {0, 0, 1}}}};
  EXPECT_THROW(symmetry_transforms(info_with(empty, no_offset)), Error);
}

TEST(MetricsSymmetry, LmoEggboxAndGlueAsStored) {
  RDPN_SKIP_WITHOUT_LMO();
  std::ifstream file(test::lmo_dir() / "models" / "models_info.json");
  const nlohmann::json all = nlohmann::json::parse(file);
  for (const char* id : {"10", "11"}) {  // one discrete 180-degree symmetry each
    const ModelInfo info = model_info_from_json(all[id], id);
    ASSERT_TRUE(is_symmetric(info));
    const auto symmetries = symmetry_transforms(info);
    ASSERT_EQ(symmetries.size(), 2u) << "obj " << id;
    // Estimated from the scans: 179.8 (eggbox) and 178.5 (glue) degrees, orthonormal to ~1e-6.
    EXPECT_NEAR(rotation_error_deg(symmetries[1].R, Eigen::Matrix3d::Identity()), 180.0, 2.0);
    EXPECT_DOUBLE_EQ(symmetries[1].t_mm.x(), all[id]["symmetries_discrete"][0][3].get<double>());
  }
  EXPECT_FALSE(is_symmetric(model_info_from_json(all["1"], "1")));
}

// ---------------------------------------------------------------------------------------------
// Accuracy scores

TEST(MetricsAccuracy, RecallIsStrictAndCountsMissesAsFailures) {
  const std::vector<double> errors = {1, 2, kInf, 3};
  EXPECT_DOUBLE_EQ(recall(errors, 2.5), 0.5);
  EXPECT_DOUBLE_EQ(recall(errors, 2.0), 0.25);  // e < th
  EXPECT_DOUBLE_EQ(recall(errors, 1e300), 0.75);
  EXPECT_DOUBLE_EQ(recall({std::nan("")}, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(recall({}, 1.0), 0.0);
  EXPECT_THROW(recall({-1.0}, 1.0), InternalError);
}

TEST(MetricsAccuracy, AucOfKnownDistributions) {
  const int n = 1000;
  std::vector<double> uniform;
  for (int i = 0; i < n; ++i) uniform.push_back((i + 0.5) * 100.0 / n);
  EXPECT_NEAR(auc(uniform, 100), 0.5, 2.0 / n);
  EXPECT_DOUBLE_EQ(auc(std::vector<double>(10, 0.0), 100), 1.0);
  EXPECT_DOUBLE_EQ(auc(std::vector<double>(10, kInf), 100), 0.0);
  EXPECT_DOUBLE_EQ(auc(std::vector<double>(10, 100.5), 100), 0.0);
  EXPECT_DOUBLE_EQ(auc({}, 100), 0.0);
}

TEST(MetricsAccuracy, AucIsVocapOnHandComputedCases) {
  // VOCap: mrec = [0, 25, 75, 100], mpre = [0, 1/2, 1, 1]: (25/2 + 50 + 25) / 100.
  EXPECT_DOUBLE_EQ(auc({75, 25}, 100), 0.875);
  // A single error below max scores 1 (each step is taken at its right end).
  EXPECT_DOUBLE_EQ(auc({50}, 100), 1.0);
  // Misses and errors above max still count in n = 4: (25/4 + 50 2/4 + 25 2/4) / 100.
  EXPECT_DOUBLE_EQ(auc({25, kInf, 75, 200}, 100), 0.4375);
  // Ties: (10 / 2 + 90) / 100.
  EXPECT_DOUBLE_EQ(auc({10, 10}, 100), 0.95);
  EXPECT_DOUBLE_EQ(auc({100}, 100), 1.0);  // e <= max is kept, as PoseCNN's D(D > max) = inf
}

TEST(MetricsAccuracy, AccuracyCurve) {
  const auto curve = accuracy_curve({10, 30, kInf, 50}, 100, 4);
  ASSERT_EQ(curve.size(), 5u);
  const double expected[5][2] = {{0, 0}, {25, 0.25}, {50, 0.5}, {75, 0.75}, {100, 0.75}};
  for (int i = 0; i < 5; ++i) {
    EXPECT_DOUBLE_EQ(curve[i].first, expected[i][0]);
    EXPECT_DOUBLE_EQ(curve[i].second, expected[i][1]);
  }
  EXPECT_THROW(accuracy_curve({1}, 100, 0), InternalError);
}

TEST(MetricsAccuracy, Bop19ThresholdSets) {
  const auto mssd = bop19_mssd_thresholds(200);
  ASSERT_EQ(mssd.size(), 10u);
  EXPECT_DOUBLE_EQ(mssd.front(), 10);
  EXPECT_DOUBLE_EQ(mssd.back(), 100);
  const auto mspd = bop19_mspd_thresholds(1280);
  ASSERT_EQ(mspd.size(), 10u);
  EXPECT_DOUBLE_EQ(mspd.front(), 10);
  EXPECT_DOUBLE_EQ(mspd.back(), 100);
  EXPECT_DOUBLE_EQ(bop19_mspd_thresholds(640)[2], 15);
  const auto vsd = bop19_vsd_correct_thresholds();
  ASSERT_EQ(vsd.size(), 10u);
  EXPECT_DOUBLE_EQ(vsd[2], 0.05 + 2 * 0.05);  // numpy.arange's 0.15000000000000002
  EXPECT_DOUBLE_EQ(vsd.back(), 0.5);
}

TEST(MetricsAccuracy, AverageRecalls) {
  // Recall at 1, 2, 3, 4: 0, 1/4, 2/4, 3/4 -> mean 3/8.
  EXPECT_DOUBLE_EQ(average_recall({1, 2, 3, kInf}, {1, 2, 3, 4}), 0.375);
  EXPECT_THROW(average_recall({1}, {}), InternalError);
  // Two instances, two taus: tau 0 errors {0.1, 0.3}, tau 1 errors {0.2, 1}; thetas 0.25, 0.5:
  // recalls 1/2, 1 (tau 0) and 1/2, 1/2 (tau 1) -> 5/8.
  EXPECT_DOUBLE_EQ(average_recall_vsd({{0.1, 0.2}, {0.3, 1.0}}, {0.25, 0.5}), 0.625);
  EXPECT_DOUBLE_EQ(average_recall_vsd({}, {0.25}), 0.0);
  EXPECT_THROW(average_recall_vsd({{0.1, 0.2}, {0.3}}, {0.25}), InternalError);
}

// ---------------------------------------------------------------------------------------------
// VSD from depth maps

/// A 10 x 10 image with a huge focal length: distance along the ray = depth (to 1e-10).
struct DepthImages {
  Intrinsics k = camera(1e6, 4.5, 4.5, 10, 10);
  std::vector<float> est = std::vector<float>(100, 0.f);
  std::vector<float> gt = std::vector<float>(100, 0.f);
  std::vector<float> test = std::vector<float>(100, 0.f);

  static size_t at(int u, int v) { return static_cast<size_t>(v) * 10 + u; }
  /// Fills [u0, u1] x [v0, v1] of `depth` with `value`.
  static void fill(std::vector<float>& depth, int u0, int u1, int v0, int v1, float value) {
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) depth[at(u, v)] = value;
    }
  }
  std::vector<double> vsd(double diameter, const VsdOptions& options = {}) const {
    return vsd_from_depths(est, gt, test, k, diameter, options);
  }
};

TEST(MetricsVsd, IdenticalPosesGiveZero) {
  DepthImages images;
  DepthImages::fill(images.gt, 2, 6, 3, 6, 1000);
  images.est = images.gt;
  for (const auto& test : {images.gt, std::vector<float>(100, 0.f)}) {
    images.test = test;
    const auto errors = images.vsd(400);
    ASSERT_EQ(errors.size(), 10u);
    for (double e : errors) EXPECT_DOUBLE_EQ(e, 0.0);
  }
}

TEST(MetricsVsd, HandComputedShift) {
  // gt: 5 x 4 = 20 pixels at 1000 mm. est: the same, its top row (5 pixels) 110 mm farther
  // (110 / 400 = 0.275 of the diameter), plus a column of 4 pixels beside it.
  // union 24, inter 20: tau <= 0.25 -> (5 + 4) / 24; tau >= 0.3 -> 4 / 24.
  DepthImages images;
  DepthImages::fill(images.gt, 2, 6, 3, 6, 1000);
  images.est = images.gt;
  DepthImages::fill(images.est, 2, 6, 3, 3, 1110);
  DepthImages::fill(images.est, 7, 7, 3, 6, 1000);
  // No measured depth, or a measured depth equal to the est / gt surface: the same masks.
  std::vector<float> measured = images.gt;
  DepthImages::fill(measured, 7, 7, 3, 6, 1000);
  for (const auto& test : {std::vector<float>(100, 0.f), measured}) {
    images.test = test;
    const auto errors = images.vsd(400);
    ASSERT_EQ(errors.size(), 10u);
    for (int i = 0; i < 10; ++i) {
      EXPECT_NEAR(errors[i], i < 5 ? 9.0 / 24 : 4.0 / 24, 1e-12) << "tau " << 0.05 * (i + 1);
    }
  }
}

TEST(MetricsVsd, OcclusionHidesGroundTruthPixels) {
  // gt: 20 pixels at 1000. The test depth sees an occluder at 500 mm over 6 of them, and the
  // surface 10 mm closer (within delta = 15) over 2 others: 14 gt pixels visible. est = gt except
  // 3 visible pixels 110 mm farther. The occluded pixels count for neither mask.
  DepthImages images;
  DepthImages::fill(images.gt, 2, 6, 3, 6, 1000);
  images.test = images.gt;
  DepthImages::fill(images.test, 2, 4, 5, 6, 500);
  DepthImages::fill(images.test, 6, 6, 5, 6, 990);
  images.est = images.gt;
  DepthImages::fill(images.est, 2, 4, 3, 3, 1110);
  const auto errors = images.vsd(400);
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(errors[i], i < 5 ? 3.0 / 14 : 0.0, 1e-12);
  // With delta = 5 the 2 pixels 10 mm behind the measurement are hidden too: 3 / 12.
  VsdOptions strict;
  strict.delta_mm = 5;
  EXPECT_NEAR(images.vsd(400, strict)[0], 3.0 / 12, 1e-12);
}

TEST(MetricsVsd, ComparesDistancesAlongTheRayNotDepths) {
  // f = 100, principal point (0, 0): pixel (9, 0)'s ray has length sqrt(1 + 0.0081); pixel
  // (0, 0)'s has length 1. A 10 mm depth step is 10 |ray| mm of distance.
  DepthImages images;
  images.k = camera(100, 0, 0, 10, 10);
  images.gt[DepthImages::at(9, 0)] = 1000;
  images.est[DepthImages::at(9, 0)] = 1010;
  VsdOptions options;
  options.normalised_by_diameter = false;
  options.taus = {10.0, 10.0 * std::sqrt(1.0081) + 1e-9};
  const auto errors = images.vsd(0, options);  // the diameter is unused here
  EXPECT_DOUBLE_EQ(errors[0], 1.0);            // 10.04 mm >= 10
  EXPECT_DOUBLE_EQ(errors[1], 0.0);
}

TEST(MetricsVsd, DefaultTausAreBop19FractionsOfTheDiameter) {
  VsdOptions options;
  const auto fractions = vsd_taus(options, 200);
  ASSERT_EQ(fractions.size(), 10u);
  EXPECT_DOUBLE_EQ(fractions[2], 0.05 + 2 * 0.05);
  EXPECT_DOUBLE_EQ(fractions.back(), 0.5);
  options.normalised_by_diameter = false;
  EXPECT_DOUBLE_EQ(vsd_taus(options, 200).back(), 100.0);
  // The same errors in mm as in fractions.
  DepthImages images;
  DepthImages::fill(images.gt, 2, 6, 3, 6, 1000);
  images.est = images.gt;
  DepthImages::fill(images.est, 2, 6, 3, 3, 1110);
  EXPECT_EQ(images.vsd(400, options), images.vsd(400));
}

TEST(MetricsVsd, EmptyUnionGivesOne) {
  DepthImages images;  // nothing rendered at all
  for (double e : images.vsd(400)) EXPECT_DOUBLE_EQ(e, 1.0);
  // gt entirely occluded and est empty.
  DepthImages::fill(images.gt, 2, 6, 3, 6, 1000);
  DepthImages::fill(images.test, 0, 9, 0, 9, 500);
  for (double e : images.vsd(400)) EXPECT_DOUBLE_EQ(e, 1.0);
}

TEST(MetricsVsd, BadInputThrows) {
  DepthImages images;
  images.test.resize(99);
  EXPECT_THROW(images.vsd(400), Error);
  images.test.resize(100);
  images.est.resize(101);
  EXPECT_THROW(images.vsd(400), Error);
  images.est.assign(100, 0.f);
  images.gt[5] = -1;
  EXPECT_THROW(images.vsd(400), Error);
  images.gt[5] = 0;
  EXPECT_THROW(images.vsd(0), Error);  // normalised by a zero diameter
  images.k.width = 0;
  EXPECT_THROW(images.vsd(400), Error);
}

// ---------------------------------------------------------------------------------------------
// VSD through the label renderer

class MetricsVsdRendered : public ::testing::Test {
 protected:
  MetricsVsdRendered() {
    db_.add(test::make_model(1, test::make_box(80, 60, 40, 2), 8));
    renderer_ = std::make_unique<LabelRenderer>(db_);
  }

  std::vector<float> scene_depth(const Pose& gt) const {
    LabelPassOptions options;
    options.amodal = false;
    return renderer_->render(k_, {GtInstance{1, gt}}, options).labels.depth_mm;
  }

  ObjectDb db_;
  std::unique_ptr<LabelRenderer> renderer_;
  Intrinsics k_ = camera(300, 79.5, 59.5, 160, 120);
  Pose gt_{rotation(0.6, {1, 2, 3}), {10, -5, 500}};
};

TEST_F(MetricsVsdRendered, IdenticalPosesGiveZeroAndAFarShiftGivesOne) {
  const double diameter = db_.at(1).info.diameter_mm;
  const auto depth_test = scene_depth(gt_);
  for (double e : vsd(*renderer_, 1, gt_, gt_, depth_test, k_, diameter)) {
    EXPECT_DOUBLE_EQ(e, 0.0);
  }
  for (const Eigen::Vector3d& shift : {Eigen::Vector3d(1000, 0, 0), Eigen::Vector3d(0, 0, 1000)}) {
    const Pose est{gt_.R, gt_.t_mm + shift};
    for (double e : vsd(*renderer_, 1, est, gt_, depth_test, k_, diameter)) {
      EXPECT_DOUBLE_EQ(e, 1.0);
    }
  }
  // A small shift: errors in (0, 1), non-increasing in tau.
  const auto errors = vsd(*renderer_, 1, {gt_.R, gt_.t_mm + Eigen::Vector3d(4, 0, 8)}, gt_,
                          depth_test, k_, diameter);
  EXPECT_GT(errors.front(), 0.0);
  EXPECT_LT(errors.front(), 1.0);
  for (size_t i = 1; i < errors.size(); ++i) EXPECT_LE(errors[i], errors[i - 1]);
}

TEST_F(MetricsVsdRendered, BadInputThrows) {
  const auto depth_test = scene_depth(gt_);
  EXPECT_THROW(vsd(*renderer_, 2, gt_, gt_, depth_test, k_, 100), Error);  // unknown obj_id
  EXPECT_THROW(vsd(*renderer_, 1, gt_, gt_, std::vector<float>(10, 0.f), k_, 100), Error);
}

}  // namespace
}  // namespace rdpn::metrics
