#pragma once
// Where the bodies of a scene go (world frame: z up, floor at z = 0, mm), for the three placement
// modes of a recipe:
//   physics: collision-free random start poses above the floor, dropped with Bullet
//            (physics.h) until they rest; the resting state is measured and bodies that
//            penetrate another by more than max_penetration_mm, lie below the floor or left the
//            room are removed;
//   upright: standing on a table top (or the floor) with their object +z axis up, random yaw,
//            footprints (bounding circles) at least min_spacing_mm apart;
//   flying:  random orientations in a ball, bounding spheres apart.
// Also returns the static surfaces (floor, walls, table) as unit meshes with per-axis scales.
#include <Eigen/Core>
#include <vector>

#include "render/geometry/pose.h"
#include "render/scene/physics.h"
#include "render/scene/recipe.h"
#include "render/util/random.h"

namespace rdpn {

/// A static surface as a placed unit mesh: a unit quad (z = 0, x, y in [-0.5, 0.5], facing +z)
/// or a unit box ([-0.5, 0.5]^3), scaled per axis then placed by world_from_unit.
struct StaticSurface {
  enum class Kind { kFloor, kWall, kTable };
  Kind kind = Kind::kFloor;
  bool box = false;  // unit box, else unit quad
  Pose world_from_unit;
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
};

struct ScenePlacement {
  std::vector<Pose> world_from_obj;  // one per body (object frame of its hull)
  std::vector<bool> kept;            // false: removed (see above); its pose is meaningless
  std::vector<StaticSurface> surfaces;
  Eigen::Vector3d shell_centre = Eigen::Vector3d::Zero();  // centre of the camera shell
  double support_z_mm = 0;  // height of the surface the objects stand on (floor or table)
  bool has_floor = false;
  double room_half_size_mm = 0;  // walls at +-this in x and y (0: no walls)
  // Physics mode only:
  SimulationResult simulation;
  RestingCheck resting;  // of the kept bodies, indexed like world_from_obj (removed ones: 0)
  int removed = 0;
};

/// Places `hulls` (object frame, mm; scaled already for procedural shapes) as `spec` says, in
/// order (put targets first: on conflicts later bodies are removed first). `collisions` are the
/// hulls' collision shapes for physics (physics.h; empty: computed here). Uses `rng` only: same
/// inputs and generator state, same placement.
ScenePlacement place_bodies(const std::vector<const ConvexHull*>& hulls, const PlacementSpec& spec,
                            Rng& rng, const std::vector<const CollisionHull*>& collisions = {});

/// The PhysicsOptions of a recipe's physics and room sections.
PhysicsOptions physics_options(const PlacementSpec& spec);

}  // namespace rdpn
