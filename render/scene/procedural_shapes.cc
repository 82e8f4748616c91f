#include "render/scene/procedural_shapes.h"

#include <algorithm>
#include <cmath>

#include "render/util/error.h"

namespace rdpn {
namespace {

constexpr int kSegments = 48;  // around the z axis
constexpr int kRings = 24;     // sphere latitude bands, torus tube segments

uint32_t add_vertex(TriangleMesh& mesh, const Eigen::Vector3f& p, const Eigen::Vector3f& n) {
  mesh.vertices_mm.push_back(p);
  mesh.normals.push_back(n.normalized());
  return static_cast<uint32_t>(mesh.vertices_mm.size() - 1);
}

TriangleMesh box_mesh() {
  TriangleMesh mesh;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {-1, 1}) {
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      Eigen::Vector3f normal = Eigen::Vector3f::Zero();
      normal(axis) = static_cast<float>(sign);
      uint32_t corner[4];
      for (int k = 0; k < 4; ++k) {
        Eigen::Vector3f p;
        p(axis) = 0.5f * sign;
        p(a) = (k == 1 || k == 2) ? 0.5f : -0.5f;
        p(b) = (k >= 2) ? 0.5f : -0.5f;
        corner[k] = add_vertex(mesh, p, normal);
      }
      // (a x b) = axis: counter-clockwise seen from outside for sign > 0, reversed otherwise.
      if (sign > 0) {
        mesh.faces.push_back({corner[0], corner[1], corner[2]});
        mesh.faces.push_back({corner[0], corner[2], corner[3]});
      } else {
        mesh.faces.push_back({corner[0], corner[2], corner[1]});
        mesh.faces.push_back({corner[0], corner[3], corner[2]});
      }
    }
  }
  return mesh;
}

// A flat disc at height z facing +z (up) or -z, as a fan around its own centre vertex.
void add_disc(TriangleMesh& mesh, float z, float radius, bool up) {
  const Eigen::Vector3f normal(0, 0, up ? 1.f : -1.f);
  const uint32_t centre = add_vertex(mesh, {0, 0, z}, normal);
  const uint32_t first = static_cast<uint32_t>(mesh.vertices_mm.size());
  for (int i = 0; i < kSegments; ++i) {
    const double phi = 2 * M_PI * i / kSegments;
    add_vertex(
        mesh,
        {static_cast<float>(radius * std::cos(phi)), static_cast<float>(radius * std::sin(phi)), z},
        normal);
  }
  for (int i = 0; i < kSegments; ++i) {
    const uint32_t a = first + i, b = first + (i + 1) % kSegments;
    if (up) {
      mesh.faces.push_back({centre, a, b});
    } else {
      mesh.faces.push_back({centre, b, a});
    }
  }
}

// The side of a (truncated) cone between z0 (radius r0) and z1 (radius r1), smooth normals.
void add_side(TriangleMesh& mesh, float z0, float r0, float z1, float r1) {
  const uint32_t first = static_cast<uint32_t>(mesh.vertices_mm.size());
  const float slope = (r0 - r1) / (z1 - z0);  // normal: (cos, sin, slope) before normalising
  for (int i = 0; i < kSegments; ++i) {
    const double phi = 2 * M_PI * i / kSegments;
    const float c = static_cast<float>(std::cos(phi)), s = static_cast<float>(std::sin(phi));
    const Eigen::Vector3f normal(c, s, slope);
    add_vertex(mesh, {r0 * c, r0 * s, z0}, normal);
    add_vertex(mesh, {r1 * c, r1 * s, z1}, normal);
  }
  for (int i = 0; i < kSegments; ++i) {
    const uint32_t a0 = first + 2 * i, a1 = a0 + 1;
    const uint32_t b0 = first + 2 * ((i + 1) % kSegments), b1 = b0 + 1;
    mesh.faces.push_back({a0, b0, b1});
    if (r1 > 0) mesh.faces.push_back({a0, b1, a1});
  }
}

TriangleMesh cylinder_mesh() {
  TriangleMesh mesh;
  add_side(mesh, -0.5f, 0.5f, 0.5f, 0.5f);
  add_disc(mesh, 0.5f, 0.5f, true);
  add_disc(mesh, -0.5f, 0.5f, false);
  return mesh;
}

TriangleMesh cone_mesh() {
  TriangleMesh mesh;
  add_side(mesh, -0.5f, 0.5f, 0.5f, 0.f);
  add_disc(mesh, -0.5f, 0.5f, false);
  return mesh;
}

TriangleMesh sphere_mesh() {
  TriangleMesh mesh;
  // Poles plus kRings - 1 latitude circles of kSegments vertices.
  const uint32_t south = add_vertex(mesh, {0, 0, -0.5f}, {0, 0, -1});
  for (int ring = 1; ring < kRings; ++ring) {
    const double theta = M_PI * ring / kRings - M_PI / 2;
    for (int i = 0; i < kSegments; ++i) {
      const double phi = 2 * M_PI * i / kSegments;
      const Eigen::Vector3f n(static_cast<float>(std::cos(theta) * std::cos(phi)),
                              static_cast<float>(std::cos(theta) * std::sin(phi)),
                              static_cast<float>(std::sin(theta)));
      add_vertex(mesh, 0.5f * n, n);
    }
  }
  const uint32_t north = add_vertex(mesh, {0, 0, 0.5f}, {0, 0, 1});
  auto at = [](int ring, int i) {  // ring in [1, kRings)
    return static_cast<uint32_t>(1 + (ring - 1) * kSegments + (i % kSegments));
  };
  for (int i = 0; i < kSegments; ++i) {
    mesh.faces.push_back({south, at(1, i + 1), at(1, i)});
    mesh.faces.push_back({north, at(kRings - 1, i), at(kRings - 1, i + 1)});
    for (int ring = 1; ring + 1 < kRings; ++ring) {
      mesh.faces.push_back({at(ring, i), at(ring, i + 1), at(ring + 1, i + 1)});
      mesh.faces.push_back({at(ring, i), at(ring + 1, i + 1), at(ring + 1, i)});
    }
  }
  return mesh;
}

TriangleMesh torus_mesh() {
  TriangleMesh mesh;
  const double major = 0.35, minor = 0.15;
  for (int i = 0; i < kSegments; ++i) {
    const double phi = 2 * M_PI * i / kSegments;
    for (int j = 0; j < kRings; ++j) {
      const double theta = 2 * M_PI * j / kRings;
      const Eigen::Vector3f n(static_cast<float>(std::cos(theta) * std::cos(phi)),
                              static_cast<float>(std::cos(theta) * std::sin(phi)),
                              static_cast<float>(std::sin(theta)));
      const Eigen::Vector3f p(static_cast<float>((major + minor * std::cos(theta)) * std::cos(phi)),
                              static_cast<float>((major + minor * std::cos(theta)) * std::sin(phi)),
                              static_cast<float>(minor * std::sin(theta)));
      add_vertex(mesh, p, n);
    }
  }
  auto at = [](int i, int j) {
    return static_cast<uint32_t>((i % kSegments) * kRings + (j % kRings));
  };
  for (int i = 0; i < kSegments; ++i) {
    for (int j = 0; j < kRings; ++j) {
      mesh.faces.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      mesh.faces.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  }
  return mesh;
}

}  // namespace

std::string shape_name(ShapeKind kind) {
  switch (kind) {
    case ShapeKind::kBox:
      return "box";
    case ShapeKind::kCylinder:
      return "cylinder";
    case ShapeKind::kSphere:
      return "sphere";
    case ShapeKind::kTorus:
      return "torus";
    case ShapeKind::kCone:
      return "cone";
  }
  return "?";
}

ShapeKind parse_shape(const std::string& name, const std::string& where) {
  for (int k = 0; k < kShapeKindCount; ++k) {
    if (shape_name(static_cast<ShapeKind>(k)) == name) return static_cast<ShapeKind>(k);
  }
  throw_input_error(where, "", "one of box, cylinder, sphere, torus, cone", "'" + name + "'");
}

TriangleMesh unit_shape_mesh(ShapeKind kind) {
  switch (kind) {
    case ShapeKind::kBox:
      return box_mesh();
    case ShapeKind::kCylinder:
      return cylinder_mesh();
    case ShapeKind::kSphere:
      return sphere_mesh();
    case ShapeKind::kTorus:
      return torus_mesh();
    case ShapeKind::kCone:
      return cone_mesh();
  }
  RDPN_CHECK(false) << "shape kind " << static_cast<int>(kind);
  return {};
}

Eigen::Vector3d sample_shape_scale(ShapeKind kind, double size_mm, Rng& rng) {
  const double a = rng.uniform(0.3, 1.0), b = rng.uniform(0.3, 1.0), c = rng.uniform(0.3, 1.0);
  switch (kind) {
    case ShapeKind::kBox:
      return Eigen::Vector3d(a, b, c) * size_mm / std::max({a, b, c});
    case ShapeKind::kCylinder:
    case ShapeKind::kCone:
      return Eigen::Vector3d(a, a, b) * size_mm / std::max(a, b);
    case ShapeKind::kSphere:
    case ShapeKind::kTorus:
      return Eigen::Vector3d::Constant(size_mm);
  }
  return Eigen::Vector3d::Constant(size_mm);
}

}  // namespace rdpn
