#include "render/scene/placement.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "render/util/error.h"

namespace rdpn {
namespace {

Eigen::Matrix3d yaw(double angle_rad) {
  return Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// Room: floor quad and four walls facing inwards, around the origin.
void add_room(const RoomSpec& room, ScenePlacement& out) {
  if (!room.enabled) return;
  out.has_floor = true;
  StaticSurface floor;
  floor.kind = StaticSurface::Kind::kFloor;
  floor.scale = Eigen::Vector3d(room.size_mm, room.size_mm, 1);
  out.surfaces.push_back(floor);
  if (!room.walls) return;
  out.room_half_size_mm = room.size_mm / 2;
  for (int side = 0; side < 4; ++side) {
    // The unit quad's +z (its face) turned to point at the room centre; its y along world z.
    const double angle = side * M_PI / 2;
    const Eigen::Vector3d inward(-std::cos(angle), -std::sin(angle), 0);
    Eigen::Matrix3d R;
    R.col(2) = inward;
    R.col(1) = Eigen::Vector3d::UnitZ();
    R.col(0) = R.col(1).cross(R.col(2));
    StaticSurface wall;
    wall.kind = StaticSurface::Kind::kWall;
    wall.world_from_unit.R = R;
    wall.world_from_unit.t_mm =
        -inward * (room.size_mm / 2) + Eigen::Vector3d(0, 0, room.wall_height_mm / 2);
    wall.scale = Eigen::Vector3d(room.size_mm, room.wall_height_mm, 1);
    out.surfaces.push_back(wall);
  }
}

void add_box(StaticSurface::Kind kind, const Eigen::Vector3d& centre, const Eigen::Vector3d& size,
             ScenePlacement& out) {
  StaticSurface box;
  box.kind = kind;
  box.box = true;
  box.world_from_unit.t_mm = centre;
  box.scale = size;
  out.surfaces.push_back(box);
}

double lowest_z(const ConvexHull& hull, const Eigen::Matrix3d& R) {
  double z = 1e300;
  for (const Eigen::Vector3d& v : hull.vertices_mm) z = std::min(z, (R * v).z());
  return z;
}

// Bounding sphere about the hull centroid (tighter than about the object origin).
double centroid_radius(const ConvexHull& hull) {
  double radius = 0;
  for (const Eigen::Vector3d& v : hull.vertices_mm) {
    radius = std::max(radius, (v - hull.centroid_mm).norm());
  }
  return radius;
}

void place_physics(const std::vector<const ConvexHull*>& hulls,
                   const std::vector<const CollisionHull*>& collisions, const PlacementSpec& spec,
                   Rng& rng, ScenePlacement& out) {
  const PhysicsSpec& p = spec.physics;
  const PhysicsOptions options = physics_options(spec);
  std::vector<PhysicsBody> bodies(hulls.size());
  std::vector<Eigen::Vector3d> centres;
  std::vector<double> radii;
  double area = p.drop_area_mm, extra_height = 0;
  for (size_t i = 0; i < hulls.size(); ++i) {
    const ConvexHull& hull = *hulls[i];
    const double radius = centroid_radius(hull);
    Pose pose;
    Eigen::Vector3d centre;
    for (int attempt = 0;; ++attempt) {
      if (attempt > 0 && attempt % 50 == 0) extra_height += 2 * radius;  // stack the start box
      pose.R = rng.rotation();
      centre =
          Eigen::Vector3d(rng.uniform(-area / 2, area / 2), rng.uniform(-area / 2, area / 2),
                          rng.uniform(p.drop_height_mm.min, p.drop_height_mm.max) + extra_height);
      // Start above the floor: the lowest hull point at least 1 mm over it.
      centre.z() = std::max(centre.z(), radius + 1.0);
      bool free = true;
      for (size_t j = 0; j < centres.size() && free; ++j) {
        free = (centre - centres[j]).norm() > radius + radii[j];
      }
      if (free) break;
    }
    pose.t_mm = centre - pose.R * hull.centroid_mm;
    centres.push_back(centre);
    radii.push_back(radius);
    bodies[i] = {&hull, pose, collisions.empty() ? nullptr : collisions[i]};
  }
  out.simulation = simulate_drop(bodies, options);
  out.world_from_obj = out.simulation.world_from_obj;
  out.kept.assign(hulls.size(), true);
  // Measure, then remove offenders one at a time (the deepest first, a later body on ties, so
  // targets are kept in preference) until the measured state is clean.
  for (;;) {
    std::vector<PhysicsBody> kept_bodies;
    std::vector<Pose> kept_poses;
    std::vector<size_t> index;
    for (size_t i = 0; i < hulls.size(); ++i) {
      if (!out.kept[i]) continue;
      kept_bodies.push_back({hulls[i], out.world_from_obj[i]});
      kept_poses.push_back(out.world_from_obj[i]);
      index.push_back(i);
    }
    const RestingCheck check = check_resting_state(kept_bodies, kept_poses, options);
    int worst = -1;
    double worst_value = 0;
    for (size_t k = 0; k < index.size(); ++k) {
      double value =
          check.body_penetration_mm[k] > p.max_penetration_mm ? check.body_penetration_mm[k] : 0.0;
      if (static_cast<int>(k) == check.lowest_body && check.lowest_z_mm < -p.max_penetration_mm) {
        value = std::max(value, 1e6);
      }
      if (static_cast<int>(k) == check.outside_body && check.outside_room_mm > 0) {
        value = std::max(value, 2e6);
      }
      if (value > 0 && value >= worst_value) {
        worst_value = value;
        worst = static_cast<int>(k);
      }
    }
    if (worst < 0) {
      out.resting = RestingCheck{};
      out.resting.body_penetration_mm.assign(hulls.size(), 0.0);
      for (size_t k = 0; k < index.size(); ++k) {
        out.resting.body_penetration_mm[index[k]] = check.body_penetration_mm[k];
      }
      out.resting.max_penetration_mm = check.max_penetration_mm;
      out.resting.pair_a = check.pair_a >= 0 ? static_cast<int>(index[check.pair_a]) : -1;
      out.resting.pair_b = check.pair_b >= 0 ? static_cast<int>(index[check.pair_b]) : -1;
      out.resting.lowest_z_mm = check.lowest_z_mm;
      out.resting.lowest_body =
          check.lowest_body >= 0 ? static_cast<int>(index[check.lowest_body]) : -1;
      out.resting.outside_room_mm = check.outside_room_mm;
      break;
    }
    out.kept[index[worst]] = false;
    ++out.removed;
  }
  // Cameras circle the centre of the drop area on the floor (as BlenderProc's BOP recipes do).
  out.shell_centre = Eigen::Vector3d::Zero();
}

void place_upright(const std::vector<const ConvexHull*>& hulls, const PlacementSpec& spec, Rng& rng,
                   ScenePlacement& out) {
  const UprightSpec& u = spec.upright;
  double top = 0, half_w = spec.room.size_mm * 0.4, half_d = half_w;
  if (u.table) {
    top = u.table_height_mm;
    half_w = u.table_width_mm / 2;
    half_d = u.table_depth_mm / 2;
    add_box(StaticSurface::Kind::kTable, {0, 0, top - u.table_thickness_mm / 2},
            {u.table_width_mm, u.table_depth_mm, u.table_thickness_mm}, out);
    const double leg = std::min(60.0, std::min(half_w, half_d) / 4);
    const double leg_height = top - u.table_thickness_mm;
    if (leg_height > 0) {
      for (int sx : {-1, 1}) {
        for (int sy : {-1, 1}) {
          add_box(StaticSurface::Kind::kTable,
                  {sx * (half_w - leg), sy * (half_d - leg), leg_height / 2},
                  {leg, leg, leg_height}, out);
        }
      }
    }
  }
  half_w *= u.area_fraction;
  half_d *= u.area_fraction;
  out.support_z_mm = top;
  out.kept.assign(hulls.size(), false);
  out.world_from_obj.assign(hulls.size(), Pose{});
  std::vector<Eigen::Vector2d> centres;
  std::vector<double> radii;
  for (size_t i = 0; i < hulls.size(); ++i) {
    const ConvexHull& hull = *hulls[i];
    const Eigen::Matrix3d R = yaw(rng.uniform(0, 2 * M_PI));
    double radius = 0;  // footprint: circle about the object origin
    for (const Eigen::Vector3d& v : hull.vertices_mm) radius = std::max(radius, v.head<2>().norm());
    for (int attempt = 0; attempt < 200; ++attempt) {
      const Eigen::Vector2d xy(rng.uniform(-half_w, half_w), rng.uniform(-half_d, half_d));
      bool free = true;
      for (size_t j = 0; j < centres.size() && free; ++j) {
        free = (xy - centres[j]).norm() >= radius + radii[j] + u.min_spacing_mm;
      }
      if (!free) continue;
      out.world_from_obj[i].R = R;
      out.world_from_obj[i].t_mm = Eigen::Vector3d(xy.x(), xy.y(), top - lowest_z(hull, R));
      out.kept[i] = true;
      centres.push_back(xy);
      radii.push_back(radius);
      break;
    }
    if (!out.kept[i]) ++out.removed;  // no room left on the table
  }
  out.shell_centre = Eigen::Vector3d(0, 0, top);
}

void place_flying(const std::vector<const ConvexHull*>& hulls, const PlacementSpec& spec, Rng& rng,
                  ScenePlacement& out) {
  std::vector<double> radii;
  double ball = 0;
  for (const ConvexHull* hull : hulls) {
    radii.push_back(centroid_radius(*hull));
    ball += 0.5 * radii.back();
  }
  const Eigen::Vector3d origin(0, 0, spec.room.enabled ? std::max(300.0, 3 * ball) : 0.0);
  std::vector<Eigen::Vector3d> centres;
  out.kept.assign(hulls.size(), true);
  for (size_t i = 0; i < hulls.size(); ++i) {
    Eigen::Vector3d centre;
    for (int attempt = 0;; ++attempt) {
      if (attempt > 0 && attempt % 50 == 0) ball *= 1.2;
      centre = origin + rng.unit_vector() * ball * std::cbrt(rng.uniform());
      bool free = true;
      for (size_t j = 0; j < centres.size() && free; ++j) {
        free = (centre - centres[j]).norm() > radii[i] + radii[j] + spec.flying.spacing_mm;
      }
      if (free) break;
    }
    centres.push_back(centre);
    Pose pose;
    pose.R = rng.rotation();
    pose.t_mm = centre - pose.R * hulls[i]->centroid_mm;
    out.world_from_obj.push_back(pose);
  }
  out.shell_centre = origin;
}

}  // namespace

PhysicsOptions physics_options(const PlacementSpec& spec) {
  const PhysicsSpec& p = spec.physics;
  PhysicsOptions o;
  o.time_step_s = p.time_step_s;
  o.min_time_s = p.min_time_s;
  o.max_time_s = p.max_time_s;
  o.rest_linear_mm_s = p.rest_linear_mm_s;
  o.rest_angular_deg_s = p.rest_angular_deg_s;
  o.check_interval_s = p.check_interval_s;
  o.friction = p.friction;
  o.rolling_friction_mm = p.rolling_friction_mm;
  o.spinning_friction_mm = p.spinning_friction_mm;
  o.restitution = p.restitution;
  o.linear_damping = p.linear_damping;
  o.angular_damping = p.angular_damping;
  o.margin_mm = p.margin_mm;
  o.solver_iterations = p.solver_iterations;
  o.room_size_mm = spec.room.size_mm;
  o.walls = spec.room.enabled && spec.room.walls;
  return o;
}

ScenePlacement place_bodies(const std::vector<const ConvexHull*>& hulls, const PlacementSpec& spec,
                            Rng& rng, const std::vector<const CollisionHull*>& collisions) {
  RDPN_CHECK(collisions.empty() || collisions.size() == hulls.size()) << "one collision per hull";
  ScenePlacement out;
  add_room(spec.room, out);
  switch (spec.mode) {
    case PlacementMode::kPhysics:
      place_physics(hulls, collisions, spec, rng, out);
      break;
    case PlacementMode::kUpright:
      place_upright(hulls, spec, rng, out);
      break;
    case PlacementMode::kFlying:
      place_flying(hulls, spec, rng, out);
      break;
  }
  return out;
}

}  // namespace rdpn
