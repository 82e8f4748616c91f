#pragma once
// Rigid-body drops with Bullet: convex bodies start at given (collision-free) poses above a floor
// (z = 0, world z up) inside four walls and are simulated with a fixed time step until they rest.
// The resting state is then measured independently of the simulator: exact hull-hull
// penetration depth (GJK/EPA on zero-margin hulls), mesh vertices inside other bodies' hulls,
// the lowest point and anything outside the room.
//
// Collision shapes are the exact convex hulls of the meshes (Bullet's btConvexHullComputer).
// A hull contains its mesh, so two hulls that do not overlap imply meshes that do not either,
// and hull-hull penetration is an upper bound of mesh-mesh penetration.
//
// Determinism: one Bullet world per call, bodies added in order, one thread, fixed step and
// iteration count: the same inputs give the same poses (Bullet is deterministic single-threaded).
// Lengths in mm at this interface (Bullet works in units of 100 mm inside).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "render/geometry/pose.h"

namespace rdpn {

/// A convex hull in its object frame: vertices and outward face planes n . x + d = 0 (n unit;
/// n . x + d <= 0 inside).
struct ConvexHull {
  std::vector<Eigen::Vector3d> vertices_mm;
  std::vector<std::vector<int>> faces;  // vertex loops, one per plane
  std::vector<Eigen::Vector4d> planes;
  double volume_mm3 = 0;
  Eigen::Vector3d centroid_mm = Eigen::Vector3d::Zero();  // of the solid

  /// Largest distance of a vertex from the object origin.
  double radius_mm() const;
  /// Signed distance of an object-frame point to the hull surface where the point is inside
  /// (negative: minus its depth); outside, a positive lower bound of the distance.
  double signed_distance_mm(const Eigen::Vector3d& point_mm) const;
  /// Exact Euclidean distance of an object-frame point to the hull (0 inside).
  double distance_mm(const Eigen::Vector3d& point_mm) const;
};

/// The exact convex hull of `points_mm`. Throws rdpn::Error naming `where` when the points span
/// no volume (fewer than 4 non-coplanar points).
ConvexHull convex_hull(const std::vector<Eigen::Vector3d>& points_mm, const std::string& where);
/// The hull of the mesh vertices scaled per axis (an affine image of a hull is the hull of the
/// image: vertices scaled, planes recomputed).
ConvexHull scaled_hull(const ConvexHull& hull, const Eigen::Vector3d& scale);

/// The simulation's collision shape of a hull: at most max_vertices of its vertices (a farthest
/// point sample refined greedily by the vertices farthest outside, until the inflation is below
/// target_mm) and the inflation: the largest distance of a hull vertex from their hull. The
/// shape (that hull grown by inflation_mm, plus the collision margin) contains the full hull,
/// so it is conservative, and its support function costs a fraction of the full hull's.
struct CollisionHull {
  std::vector<Eigen::Vector3d> vertices_mm;
  double inflation_mm = 0;
};
CollisionHull collision_hull(const ConvexHull& hull, int max_vertices = 256,
                             double target_mm = 0.3);
/// The collision hull of the hull scaled per axis: vertices scaled, inflation times the largest
/// scale (a bound: distances grow at most by it).
CollisionHull scaled_collision_hull(const CollisionHull& unit, const Eigen::Vector3d& scale);

struct PhysicsOptions {
  double time_step_s = 1.0 / 240;
  double min_time_s = 1.0, max_time_s = 6.0;
  // At rest: over each window of check_interval_s, every body moved and turned less than these
  // mean speeds allow (resting contacts jitter in place: velocities are not a good test).
  double rest_linear_mm_s = 10, rest_angular_deg_s = 6;  // BlenderProc's: 1 cm, 0.1 rad per s
  double check_interval_s = 0.25;
  double friction = 0.9, restitution = 0;
  double linear_damping = 0.6, angular_damping = 0.6;
  double rolling_friction_mm = 1.0;   // resists rolling (lever arm of the normal force)
  double spinning_friction_mm = 1.0;  // resists spinning about the contact normal
  double margin_mm = 0.5;  // Bullet collision margin: max(this, the CollisionHull's inflation)
  int solver_iterations = 20;
  double density_kg_m3 = 1000;  // mass = density * hull volume
  // The room: floor z = 0; walls at x, y = +-room_size_mm / 2 (when walls).
  double room_size_mm = 4000;
  bool walls = true;
};

/// One body: its hull (object frame, mm; kept by pointer, must outlive the call) and start pose.
/// `collision` (optional, e.g. cached per model) is collision_hull(*hull); computed when null.
struct PhysicsBody {
  const ConvexHull* hull = nullptr;
  Pose world_from_obj;
  const CollisionHull* collision = nullptr;
};

struct SimulationResult {
  std::vector<Pose> world_from_obj;  // resting poses, one per body
  double simulated_s = 0;
  int steps = 0;
  bool at_rest = false;  // false: stopped at max_time_s while something still moved
};

/// Drops the bodies and simulates until every body is at rest (after min_time_s) or max_time_s.
SimulationResult simulate_drop(const std::vector<PhysicsBody>& bodies,
                               const PhysicsOptions& options);

/// Measured resting state (see the top of this file). Pairs and bodies are indices of `bodies`.
struct RestingCheck {
  double max_penetration_mm = 0;            // deepest hull-hull overlap (0 when none touches)
  int pair_a = -1, pair_b = -1;             // the pair with it
  std::vector<double> body_penetration_mm;  // per body: its deepest overlap with any other
  double lowest_z_mm = 0;                   // the lowest hull (= mesh) vertex over all bodies
  int lowest_body = -1;
  double outside_room_mm = 0;  // farthest any vertex reaches past a wall (0: all inside)
  int outside_body = -1;
};

/// Measures poses `world_from_obj` of `bodies` (their start poses are ignored).
RestingCheck check_resting_state(const std::vector<PhysicsBody>& bodies,
                                 const std::vector<Pose>& world_from_obj,
                                 const PhysicsOptions& options);

/// Deepest point of `points_mm` (object frame of body a, e.g. its mesh vertices) inside body b's
/// hull, both placed by their poses; 0 when no point is inside. A mesh-level cross-check of the
/// hull-hull measurement.
double max_point_depth_mm(const std::vector<Eigen::Vector3d>& points_mm, const Pose& world_from_a,
                          const ConvexHull& hull_b, const Pose& world_from_b);

}  // namespace rdpn
