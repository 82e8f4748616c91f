// Physics drops (physics.h, placement.h): bodies come to rest on the floor without
// interpenetration (measured independently: exact hull-hull depth and mesh vertices inside other
// hulls), nothing below the floor or outside the room; the simulation is deterministic; the
// hull and distance queries have closed-form answers.
#include <gtest/gtest.h>

#include <cmath>

#include "render/scene/physics.h"
#include "render/scene/placement.h"
#include "render/scene/procedural_shapes.h"
#include "render/util/error.h"
#include "render/util/random.h"
#include "tests/render/test_meshes.h"

namespace rdpn {
namespace {

std::vector<Eigen::Vector3d> points_of(const TriangleMesh& mesh,
                                       const Eigen::Vector3d& scale = Eigen::Vector3d::Ones()) {
  std::vector<Eigen::Vector3d> points;
  for (const Eigen::Vector3f& v : mesh.vertices_mm) {
    points.push_back(v.cast<double>().cwiseProduct(scale));
  }
  return points;
}

TEST(PhysicsHull, BoxHullIsExact) {
  const ConvexHull hull = convex_hull(points_of(test::make_box(100, 60, 40, 3)), "box");
  EXPECT_EQ(hull.vertices_mm.size(), 8u);
  EXPECT_EQ(hull.planes.size(), 6u);  // coplanar triangles merged into faces
  EXPECT_NEAR(hull.volume_mm3, 100.0 * 60 * 40, 1e-3);
  EXPECT_NEAR(hull.centroid_mm.norm(), 0, 1e-9);
  EXPECT_NEAR(hull.signed_distance_mm({0, 0, 0}), -20, 1e-9);  // nearest face: z = +-20
  EXPECT_NEAR(hull.signed_distance_mm({0, 0, 25}), 5, 1e-9);
  EXPECT_NEAR(hull.distance_mm({53, 33, 0}), std::sqrt(9.0 + 9.0), 1e-6);  // off an edge
  EXPECT_NEAR(hull.distance_mm({0, 0, 0}), 0, 0);
  EXPECT_THROW(convex_hull(points_of(test::make_quad(0, 0, 1, 1)), "flat"), Error);
}

TEST(PhysicsHull, CollisionHullContainsTheFullHull) {
  const ConvexHull sphere =
      convex_hull(points_of(unit_shape_mesh(ShapeKind::kSphere), {120, 120, 120}), "sphere");
  ASSERT_GT(sphere.vertices_mm.size(), 256u);
  const CollisionHull reduced = collision_hull(sphere, 64);
  EXPECT_EQ(reduced.vertices_mm.size(), 64u);
  EXPECT_GT(reduced.inflation_mm, 0);
  EXPECT_LT(reduced.inflation_mm, 10);
  const ConvexHull small = convex_hull(reduced.vertices_mm, "reduced");
  for (const Eigen::Vector3d& v : sphere.vertices_mm) {
    EXPECT_LE(small.distance_mm(v), reduced.inflation_mm);
  }
}

TEST(PhysicsCheck, MeasuresKnownOverlapsFloorAndWalls) {
  const ConvexHull box = convex_hull(points_of(test::make_box(100, 100, 100, 1)), "box");
  std::vector<PhysicsBody> bodies = {{&box, {}}, {&box, {}}};
  std::vector<Pose> poses(2);
  poses[0].t_mm = {0, 0, 50};
  poses[1].t_mm = {90, 20, 40};  // overlaps the first by 10 mm in x, 10 mm into the floor
  PhysicsOptions options;
  options.room_size_mm = 200;  // walls at +-100: the second box reaches 40 mm past one
  const RestingCheck check = check_resting_state(bodies, poses, options);
  EXPECT_NEAR(check.max_penetration_mm, 10, 0.05);
  EXPECT_EQ(check.pair_a, 0);
  EXPECT_EQ(check.pair_b, 1);
  EXPECT_NEAR(check.lowest_z_mm, -10, 1e-9);
  EXPECT_EQ(check.lowest_body, 1);
  EXPECT_NEAR(check.outside_room_mm, 40, 1e-9);
  EXPECT_NEAR(max_point_depth_mm(box.vertices_mm, poses[1], box, poses[0]), 10, 1e-9);
  poses[1].t_mm = {101, 0, 50};  // 1 mm apart
  EXPECT_EQ(check_resting_state(bodies, poses, options).max_penetration_mm, 0);
}

// A pile of boxes, cylinders, spheres, tori and cones dropped into a small area.
class PhysicsDrop : public ::testing::Test {
 protected:
  void SetUp() override {
    Rng rng(7, 0);
    for (int i = 0; i < 14; ++i) {
      const ShapeKind kind = static_cast<ShapeKind>(i % kShapeKindCount);
      const Eigen::Vector3d scale = sample_shape_scale(kind, rng.uniform(40, 110), rng);
      meshes_.push_back(points_of(unit_shape_mesh(kind), scale));
      hulls_.push_back(convex_hull(meshes_.back(), shape_name(kind)));
    }
    for (const ConvexHull& hull : hulls_) collisions_.push_back(collision_hull(hull));
    spec_.mode = PlacementMode::kPhysics;
    spec_.room.size_mm = 1000;
    spec_.physics.drop_area_mm = 160;  // small: the bodies must pile up
    spec_.physics.drop_height_mm = {50, 300};
  }
  ScenePlacement drop(uint64_t seed) const {
    std::vector<const ConvexHull*> hulls;
    std::vector<const CollisionHull*> collisions;
    for (size_t i = 0; i < hulls_.size(); ++i) {
      hulls.push_back(&hulls_[i]);
      collisions.push_back(&collisions_[i]);
    }
    Rng rng(seed, 1);
    return place_bodies(hulls, spec_, rng, collisions);
  }
  std::vector<std::vector<Eigen::Vector3d>> meshes_;
  std::vector<ConvexHull> hulls_;
  std::vector<CollisionHull> collisions_;
  PlacementSpec spec_;
};

TEST_F(PhysicsDrop, RestsWithoutInterpenetrationAboveTheFloor) {
  for (uint64_t seed : {1, 2}) {
    const ScenePlacement placed = drop(seed);
    EXPECT_TRUE(placed.simulation.at_rest) << "seed " << seed;
    EXPECT_LE(placed.removed, 1) << "seed " << seed;
    // The measurement of the placement itself...
    EXPECT_LE(placed.resting.max_penetration_mm, 1.0);
    EXPECT_GE(placed.resting.lowest_z_mm, -1.0);
    EXPECT_EQ(placed.resting.outside_room_mm, 0);
    // ... and an independent mesh-level one: no vertex of a body deeper than 1 mm inside another
    // body's hull, none below the floor.
    double deepest = 0, lowest = 1e300, highest = 0;
    int touching = 0;  // pairs in contact: a vertex of one within 3 mm of the other's hull
    for (size_t a = 0; a < hulls_.size(); ++a) {
      if (!placed.kept[a]) continue;
      double body_lowest = 1e300;
      for (const Eigen::Vector3d& v : meshes_[a]) {
        const Eigen::Vector3d w = placed.world_from_obj[a].apply(v);
        body_lowest = std::min(body_lowest, w.z());
        highest = std::max(highest, w.z());
      }
      lowest = std::min(lowest, body_lowest);
      for (size_t b = 0; b < hulls_.size(); ++b) {
        if (a == b || !placed.kept[b]) continue;
        deepest = std::max(deepest, max_point_depth_mm(meshes_[a], placed.world_from_obj[a],
                                                       hulls_[b], placed.world_from_obj[b]));
        if (b < a) continue;
        const Pose b_from_a = placed.world_from_obj[b].inverse() * placed.world_from_obj[a];
        double gap = 1e300;
        for (const Eigen::Vector3d& v : hulls_[a].vertices_mm) {
          gap = std::min(gap, hulls_[b].distance_mm(b_from_a.apply(v)));
        }
        touching += gap < 3 ? 1 : 0;
      }
    }
    EXPECT_LE(deepest, 1.0) << "seed " << seed;
    EXPECT_GE(lowest, -1.0) << "seed " << seed;
    EXPECT_LE(lowest, 3.0) << "something must rest on the floor";
    EXPECT_LT(highest, 400) << "everything fell";
    EXPECT_GE(touching, 2) << "14 bodies dropped on a 160 mm square must touch";
  }
}

TEST_F(PhysicsDrop, SameInputsGiveTheSamePoses) {
  const ScenePlacement a = drop(3), b = drop(3);
  ASSERT_EQ(a.world_from_obj.size(), b.world_from_obj.size());
  EXPECT_EQ(a.simulation.steps, b.simulation.steps);
  for (size_t i = 0; i < a.world_from_obj.size(); ++i) {
    EXPECT_EQ(a.world_from_obj[i].R, b.world_from_obj[i].R);
    EXPECT_EQ(a.world_from_obj[i].t_mm, b.world_from_obj[i].t_mm);
  }
  const ScenePlacement c = drop(4);
  EXPECT_NE(a.world_from_obj[0].t_mm, c.world_from_obj[0].t_mm);
}

TEST(PhysicsSingle, ATiltedBoxLandsFlat) {
  const ConvexHull box = convex_hull(points_of(test::make_box(120, 80, 40, 1)), "box");
  PhysicsBody body{&box, {}};
  body.world_from_obj.R =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  body.world_from_obj.t_mm = {0, 0, 200};
  const SimulationResult result = simulate_drop({body}, PhysicsOptions{});
  ASSERT_TRUE(result.at_rest);
  const Pose& pose = result.world_from_obj[0];
  // Resting on its largest face: the box's z axis vertical, its centre 20 mm (+ margin) up.
  EXPECT_GT(std::abs(pose.R(2, 2)), 0.999);
  EXPECT_NEAR(pose.t_mm.z(), 20.5, 0.5);
}

}  // namespace
}  // namespace rdpn
