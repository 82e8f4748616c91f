#include "render/scene/physics.h"

#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkEpa2.h>
#include <LinearMath/btConvexHullComputer.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "render/util/error.h"

namespace rdpn {
namespace {

constexpr double kMmPerUnit = 100;  // Bullet works best with bodies of 0.05 .. 10 units

btVector3 to_bt(const Eigen::Vector3d& mm) {
  return btVector3(static_cast<btScalar>(mm.x() / kMmPerUnit),
                   static_cast<btScalar>(mm.y() / kMmPerUnit),
                   static_cast<btScalar>(mm.z() / kMmPerUnit));
}

Eigen::Vector3d from_bt(const btVector3& v) {
  return Eigen::Vector3d(v.x(), v.y(), v.z()) * kMmPerUnit;
}

// Bullet bodies have their origin at the centre of mass: the hull's centroid.
btTransform body_transform(const Pose& world_from_obj, const Eigen::Vector3d& centroid_mm) {
  const Eigen::Vector3d origin = world_from_obj.apply(centroid_mm);
  const Eigen::Quaterniond q(world_from_obj.R);
  return btTransform(btQuaternion(static_cast<btScalar>(q.x()), static_cast<btScalar>(q.y()),
                                  static_cast<btScalar>(q.z()), static_cast<btScalar>(q.w())),
                     to_bt(origin));
}

Pose pose_from_body(const btTransform& transform, const Eigen::Vector3d& centroid_mm) {
  const btQuaternion q = transform.getRotation();
  Pose world_from_obj;
  world_from_obj.R = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
  world_from_obj.t_mm = from_bt(transform.getOrigin()) - world_from_obj.R * centroid_mm;
  return world_from_obj;
}

// Plane through a face loop (Newell's method), oriented away from `inside`.
Eigen::Vector4d face_plane(const std::vector<Eigen::Vector3d>& loop,
                           const Eigen::Vector3d& inside) {
  Eigen::Vector3d normal = Eigen::Vector3d::Zero(), centre = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < loop.size(); ++i) {
    const Eigen::Vector3d& a = loop[i];
    const Eigen::Vector3d& b = loop[(i + 1) % loop.size()];
    normal += Eigen::Vector3d((a.y() - b.y()) * (a.z() + b.z()), (a.z() - b.z()) * (a.x() + b.x()),
                              (a.x() - b.x()) * (a.y() + b.y()));
    centre += a;
  }
  centre /= static_cast<double>(loop.size());
  normal.normalize();
  if (normal.dot(centre - inside) < 0) normal = -normal;
  return Eigen::Vector4d(normal.x(), normal.y(), normal.z(), -normal.dot(centre));
}

// Planes, volume and centroid of a hull from its vertices and face loops.
void finish_hull(const std::vector<std::vector<int>>& faces, ConvexHull& hull) {
  hull.faces = faces;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& v : hull.vertices_mm) mean += v;
  mean /= static_cast<double>(hull.vertices_mm.size());
  hull.planes.clear();
  hull.volume_mm3 = 0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (const std::vector<int>& face : faces) {
    std::vector<Eigen::Vector3d> loop;
    for (int index : face) loop.push_back(hull.vertices_mm[index]);
    const Eigen::Vector4d plane = face_plane(loop, mean);
    hull.planes.push_back(plane);
    // Tetrahedra from the interior point `mean` over a fan of the face.
    for (size_t i = 1; i + 1 < loop.size(); ++i) {
      const Eigen::Vector3d a = loop[0] - mean, b = loop[i] - mean, c = loop[i + 1] - mean;
      const double volume = std::abs(a.dot(b.cross(c))) / 6;
      hull.volume_mm3 += volume;
      moment += volume * (mean + (loop[0] + loop[i] + loop[i + 1] - 3 * mean) / 4);
    }
  }
  hull.centroid_mm = hull.volume_mm3 > 0 ? Eigen::Vector3d(moment / hull.volume_mm3) : mean;
}

// A Bullet shape through `points_mm` about `centroid_mm`, in Bullet units.
std::unique_ptr<btConvexHullShape> points_shape(const std::vector<Eigen::Vector3d>& points_mm,
                                                const Eigen::Vector3d& centroid_mm,
                                                double margin_mm) {
  auto shape = std::make_unique<btConvexHullShape>();
  for (const Eigen::Vector3d& v : points_mm) shape->addPoint(to_bt(v - centroid_mm), false);
  shape->recalcLocalAabb();
  shape->setMargin(static_cast<btScalar>(margin_mm / kMmPerUnit));
  return shape;
}

}  // namespace

CollisionHull collision_hull(const ConvexHull& hull, int max_vertices, double target_mm) {
  CollisionHull out;
  const size_t n = hull.vertices_mm.size();
  if (static_cast<int>(n) <= max_vertices) {
    out.vertices_mm = hull.vertices_mm;
    return out;
  }
  // Start from a farthest-point sample, then add, in rounds, the full-hull vertices farthest
  // from the reduced hull (the ones that set the inflation) until it is small enough.
  std::vector<bool> chosen(n, false);
  std::vector<double> spread(n, 1e300);
  size_t next = 0;
  for (size_t i = 0; i < n; ++i) {
    if ((hull.vertices_mm[i] - hull.centroid_mm).squaredNorm() >
        (hull.vertices_mm[next] - hull.centroid_mm).squaredNorm()) {
      next = i;
    }
  }
  const int seed_count = std::max(4, max_vertices * 3 / 4);
  for (int k = 0; k < seed_count; ++k) {
    chosen[next] = true;
    out.vertices_mm.push_back(hull.vertices_mm[next]);
    size_t farthest = 0;
    for (size_t i = 0; i < n; ++i) {
      spread[i] = std::min(spread[i], (hull.vertices_mm[i] - hull.vertices_mm[next]).squaredNorm());
      if (spread[i] > spread[farthest]) farthest = i;
    }
    next = farthest;
  }
  std::vector<double> distance(n, 0.0);
  for (;;) {
    // Distance of a convex set is convex: the vertices bound the distance of the whole hull.
    const ConvexHull reduced = convex_hull(out.vertices_mm, "reduced hull");
    std::vector<size_t> order;
    out.inflation_mm = 0;
    for (size_t i = 0; i < n; ++i) {
      distance[i] = chosen[i] ? 0.0 : reduced.distance_mm(hull.vertices_mm[i]);
      out.inflation_mm = std::max(out.inflation_mm, distance[i]);
      if (distance[i] > target_mm) order.push_back(i);
    }
    const int room = max_vertices - static_cast<int>(out.vertices_mm.size());
    if (order.empty() || room <= 0) break;
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
      return distance[a] != distance[b] ? distance[a] > distance[b] : a < b;
    });
    const size_t round = std::min<size_t>({order.size(), static_cast<size_t>(room), 4});
    for (size_t k = 0; k < round; ++k) {
      chosen[order[k]] = true;
      out.vertices_mm.push_back(hull.vertices_mm[order[k]]);
    }
  }
  out.inflation_mm = out.inflation_mm * (1 + 1e-6) + 1e-4;  // rounding of the float shape
  return out;
}

CollisionHull scaled_collision_hull(const CollisionHull& unit, const Eigen::Vector3d& scale) {
  CollisionHull out;
  for (const Eigen::Vector3d& v : unit.vertices_mm)
    out.vertices_mm.push_back(v.cwiseProduct(scale));
  out.inflation_mm = unit.inflation_mm * scale.cwiseAbs().maxCoeff();
  return out;
}

double ConvexHull::radius_mm() const {
  double radius = 0;
  for (const Eigen::Vector3d& v : vertices_mm) radius = std::max(radius, v.norm());
  return radius;
}

double ConvexHull::signed_distance_mm(const Eigen::Vector3d& point_mm) const {
  double distance = -1e300;
  for (const Eigen::Vector4d& plane : planes) {
    distance = std::max(distance, plane.head<3>().dot(point_mm) + plane.w());
  }
  return distance;
}

namespace {

// Distance from p to triangle abc (Ericson, Real-Time Collision Detection, 5.1.5).
double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                               const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
  }
  const double denom = 1 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

}  // namespace

double ConvexHull::distance_mm(const Eigen::Vector3d& point_mm) const {
  if (signed_distance_mm(point_mm) <= 0) return 0;
  // Outside, the nearest point lies on the boundary: the nearest of the faces' triangles.
  double distance = 1e300;
  for (const std::vector<int>& face : faces) {
    for (size_t i = 1; i + 1 < face.size(); ++i) {
      distance = std::min(
          distance, point_triangle_distance(point_mm, vertices_mm[face[0]], vertices_mm[face[i]],
                                            vertices_mm[face[i + 1]]));
    }
  }
  return distance;
}

ConvexHull convex_hull(const std::vector<Eigen::Vector3d>& points_mm, const std::string& where) {
  if (points_mm.size() < 4) {
    throw_input_error(where, "convex hull", "at least 4 points spanning a volume",
                      std::to_string(points_mm.size()) + " points");
  }
  btConvexHullComputer computer;
  computer.compute(points_mm.data()->data(), sizeof(Eigen::Vector3d),
                   static_cast<int>(points_mm.size()), 0, 0);
  // The computer works in float: snap its vertices back to the input points they came from, so
  // that hull vertices are exactly mesh vertices (lowest points, depths are exact).
  ConvexHull hull;
  for (int i = 0; i < computer.vertices.size(); ++i) {
    const Eigen::Vector3d v(computer.vertices[i].x(), computer.vertices[i].y(),
                            computer.vertices[i].z());
    size_t nearest = 0;
    double best = 1e300;
    for (size_t j = 0; j < points_mm.size() && best > 0; ++j) {
      const double d = (points_mm[j] - v).squaredNorm();
      if (d < best) best = d, nearest = j;
    }
    hull.vertices_mm.push_back(points_mm[nearest]);
  }
  std::vector<std::vector<int>> faces;
  for (int f = 0; f < computer.faces.size(); ++f) {
    const btConvexHullComputer::Edge* first = &computer.edges[computer.faces[f]];
    const btConvexHullComputer::Edge* edge = first;
    std::vector<int> loop;
    do {
      loop.push_back(edge->getSourceVertex());
      edge = edge->getNextEdgeOfFace();
    } while (edge != first && loop.size() <= hull.vertices_mm.size());
    if (loop.size() >= 3) faces.push_back(loop);
  }
  if (hull.vertices_mm.size() < 4 || faces.size() < 4) {
    throw_input_error(where, "convex hull", "points spanning a volume",
                      "flat or degenerate points");
  }
  finish_hull(faces, hull);
  if (!(hull.volume_mm3 > 0)) {
    throw_input_error(where, "convex hull", "points spanning a volume", "zero volume");
  }
  return hull;
}

ConvexHull scaled_hull(const ConvexHull& hull, const Eigen::Vector3d& scale) {
  std::vector<Eigen::Vector3d> points;
  points.reserve(hull.vertices_mm.size());
  for (const Eigen::Vector3d& v : hull.vertices_mm) points.push_back(v.cwiseProduct(scale));
  return convex_hull(points, "scaled hull");
}

SimulationResult simulate_drop(const std::vector<PhysicsBody>& bodies,
                               const PhysicsOptions& options) {
  btDefaultCollisionConfiguration configuration;
  btCollisionDispatcher dispatcher(&configuration);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &configuration);
  world.setGravity(btVector3(0, 0, static_cast<btScalar>(-9810.0 / kMmPerUnit)));
  world.getSolverInfo().m_numIterations = options.solver_iterations;

  // Static floor and walls: planes facing into the room.
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btRigidBody>> rigid;
  auto add_plane = [&](const btVector3& normal, double offset_mm) {
    shapes.push_back(std::make_unique<btStaticPlaneShape>(
        normal, static_cast<btScalar>(offset_mm / kMmPerUnit)));
    btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, shapes.back().get());
    info.m_friction = static_cast<btScalar>(options.friction);
    info.m_restitution = static_cast<btScalar>(options.restitution);
    info.m_rollingFriction = static_cast<btScalar>(options.rolling_friction_mm / kMmPerUnit);
    info.m_spinningFriction = static_cast<btScalar>(options.spinning_friction_mm / kMmPerUnit);
    rigid.push_back(std::make_unique<btRigidBody>(info));
    world.addRigidBody(rigid.back().get());
  };
  add_plane(btVector3(0, 0, 1), 0);
  if (options.walls) {
    const double half = options.room_size_mm / 2;
    add_plane(btVector3(1, 0, 0), -half);
    add_plane(btVector3(-1, 0, 0), -half);
    add_plane(btVector3(0, 1, 0), -half);
    add_plane(btVector3(0, -1, 0), -half);
  }
  const size_t first_dynamic = rigid.size();
  for (const PhysicsBody& body : bodies) {
    RDPN_CHECK(body.hull != nullptr) << "physics body without a hull";
    const CollisionHull collision = body.collision ? *body.collision : collision_hull(*body.hull);
    // The reduced hull grown by its inflation contains the full hull; the collision margin is
    // that growth (at least margin_mm).
    shapes.push_back(points_shape(collision.vertices_mm, body.hull->centroid_mm,
                                  std::max(options.margin_mm, collision.inflation_mm)));
    const double volume_m3 = body.hull->volume_mm3 * 1e-9;
    const btScalar mass = static_cast<btScalar>(std::max(1e-4, options.density_kg_m3 * volume_m3));
    btVector3 inertia(0, 0, 0);
    shapes.back()->calculateLocalInertia(mass, inertia);
    btRigidBody::btRigidBodyConstructionInfo info(mass, nullptr, shapes.back().get(), inertia);
    info.m_startWorldTransform = body_transform(body.world_from_obj, body.hull->centroid_mm);
    info.m_friction = static_cast<btScalar>(options.friction);
    info.m_restitution = static_cast<btScalar>(options.restitution);
    info.m_linearDamping = static_cast<btScalar>(options.linear_damping);
    info.m_angularDamping = static_cast<btScalar>(options.angular_damping);
    info.m_rollingFriction = static_cast<btScalar>(options.rolling_friction_mm / kMmPerUnit);
    info.m_spinningFriction = static_cast<btScalar>(options.spinning_friction_mm / kMmPerUnit);
    rigid.push_back(std::make_unique<btRigidBody>(info));
    rigid.back()->setActivationState(DISABLE_DEACTIVATION);  // our rest criterion, not sleeping
    world.addRigidBody(rigid.back().get());
  }

  SimulationResult result;
  const int check_every =
      std::max(1, static_cast<int>(std::lround(options.check_interval_s / options.time_step_s)));
  const int max_steps = static_cast<int>(std::ceil(options.max_time_s / options.time_step_s));
  const double window_s = check_every * options.time_step_s;
  std::vector<btTransform> window_start;
  for (size_t i = 0; i < bodies.size(); ++i) {
    window_start.push_back(rigid[first_dynamic + i]->getWorldTransform());
  }
  const btScalar step = static_cast<btScalar>(options.time_step_s);
  while (result.steps < max_steps) {
    world.stepSimulation(step, 0);  // exactly one internal step of `step` seconds
    ++result.steps;
    result.simulated_s = result.steps * options.time_step_s;
    if (result.steps % check_every != 0) continue;
    if (result.simulated_s < options.min_time_s) {
      for (size_t i = 0; i < bodies.size(); ++i) {
        window_start[i] = rigid[first_dynamic + i]->getWorldTransform();
      }
      continue;
    }
    // At rest: over the last window every body's mean speed stayed below the thresholds
    // (displacement, not instantaneous velocity: resting contacts jitter in place).
    bool resting = true;
    for (size_t i = 0; i < bodies.size(); ++i) {
      const btTransform& now = rigid[first_dynamic + i]->getWorldTransform();
      const double moved_mm = from_bt(now.getOrigin() - window_start[i].getOrigin()).norm();
      const double turned_rad =
          (now.getRotation() * window_start[i].getRotation().inverse()).getAngle();
      const double turned = std::min(turned_rad, 2 * M_PI - turned_rad);
      resting = resting && moved_mm <= options.rest_linear_mm_s * window_s &&
                turned <= options.rest_angular_deg_s * M_PI / 180 * window_s;
      window_start[i] = now;
    }
    if (resting) {
      result.at_rest = true;
      break;
    }
  }
  if (bodies.empty()) result.at_rest = true;
  for (size_t i = 0; i < bodies.size(); ++i) {
    result.world_from_obj.push_back(
        pose_from_body(rigid[first_dynamic + i]->getWorldTransform(), bodies[i].hull->centroid_mm));
  }
  for (auto& body : rigid) world.removeRigidBody(body.get());
  return result;
}

RestingCheck check_resting_state(const std::vector<PhysicsBody>& bodies,
                                 const std::vector<Pose>& world_from_obj,
                                 const PhysicsOptions& options) {
  RDPN_CHECK(bodies.size() == world_from_obj.size()) << "one pose per body";
  const size_t n = bodies.size();
  RestingCheck check;
  check.body_penetration_mm.assign(n, 0.0);
  check.lowest_z_mm = n ? 1e300 : 0;
  std::vector<Eigen::Vector3d> lo(n), hi(n);
  const double half = options.room_size_mm / 2;
  for (size_t i = 0; i < n; ++i) {
    lo[i] = Eigen::Vector3d::Constant(1e300);
    hi[i] = Eigen::Vector3d::Constant(-1e300);
    for (const Eigen::Vector3d& v : bodies[i].hull->vertices_mm) {
      const Eigen::Vector3d w = world_from_obj[i].apply(v);
      lo[i] = lo[i].cwiseMin(w);
      hi[i] = hi[i].cwiseMax(w);
    }
    if (lo[i].z() < check.lowest_z_mm) {
      check.lowest_z_mm = lo[i].z();
      check.lowest_body = static_cast<int>(i);
    }
    if (options.walls) {
      const double outside =
          std::max({hi[i].x() - half, -half - lo[i].x(), hi[i].y() - half, -half - lo[i].y(), 0.0});
      if (outside > check.outside_room_mm) {
        check.outside_room_mm = outside;
        check.outside_body = static_cast<int>(i);
      }
    }
  }
  // Exact hull-hull penetration depth: zero-margin shapes, GJK for the distance, EPA inside.
  std::vector<std::unique_ptr<btConvexHullShape>> shapes;
  std::vector<btTransform> transforms;
  for (size_t i = 0; i < n; ++i) {
    shapes.push_back(points_shape(bodies[i].hull->vertices_mm, bodies[i].hull->centroid_mm, 0));
    transforms.push_back(body_transform(world_from_obj[i], bodies[i].hull->centroid_mm));
  }
  for (size_t a = 0; a < n; ++a) {
    for (size_t b = a + 1; b < n; ++b) {
      if ((lo[a].array() > hi[b].array()).any() || (lo[b].array() > hi[a].array()).any()) continue;
      btGjkEpaSolver2::sResults results;
      const btVector3 guess = transforms[b].getOrigin() - transforms[a].getOrigin();
      if (!btGjkEpaSolver2::SignedDistance(shapes[a].get(), transforms[a], shapes[b].get(),
                                           transforms[b], guess, results)) {
        continue;  // EPA failed: the shapes barely touch (degenerate contact)
      }
      const double depth = std::max(0.0, -static_cast<double>(results.distance) * kMmPerUnit);
      check.body_penetration_mm[a] = std::max(check.body_penetration_mm[a], depth);
      check.body_penetration_mm[b] = std::max(check.body_penetration_mm[b], depth);
      if (depth > check.max_penetration_mm) {
        check.max_penetration_mm = depth;
        check.pair_a = static_cast<int>(a);
        check.pair_b = static_cast<int>(b);
      }
    }
  }
  return check;
}

double max_point_depth_mm(const std::vector<Eigen::Vector3d>& points_mm, const Pose& world_from_a,
                          const ConvexHull& hull_b, const Pose& world_from_b) {
  const Pose b_from_a = world_from_b.inverse() * world_from_a;
  double depth = 0;
  for (const Eigen::Vector3d& p : points_mm) {
    depth = std::max(depth, -hull_b.signed_distance_mm(b_from_a.apply(p)));
  }
  return depth;
}

}  // namespace rdpn
