#pragma once
// Procedural distractor shapes: closed unit meshes (object frame, centred at the origin, outward
// counter-clockwise faces, per-vertex normals) that a scene stretches with a per-axis scale
// (ExtraInstance::scale) into boxes, cylinders, spheres, tori and cones of any size. One mesh per
// kind is registered once per LabelRenderer.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "render/geometry/mesh.h"
#include "render/util/random.h"

namespace rdpn {

enum class ShapeKind : int { kBox = 0, kCylinder = 1, kSphere = 2, kTorus = 3, kCone = 4 };
constexpr int kShapeKindCount = 5;

/// "box", "cylinder", "sphere", "torus", "cone".
std::string shape_name(ShapeKind kind);
/// Parses a name as above; throws rdpn::Error naming `where` otherwise.
ShapeKind parse_shape(const std::string& name, const std::string& where);

/// The unit mesh of a kind. Its bounding box is [-0.5, 0.5]^3 except the torus (tube radius
/// 0.15 around a circle of radius 0.35: z in [-0.15, 0.15]). Cylinder, cone and torus are round
/// about the z axis; the cone's apex is at z = +0.5. Smooth parts have smooth normals, flat
/// faces and rims their own (duplicated) vertices.
TriangleMesh unit_shape_mesh(ShapeKind kind);

/// A random per-axis scale (mm) for a shape whose largest extent is `size_mm`: boxes get three
/// independent extents in [0.3, 1] x size; round shapes keep equal x and y (spheres and tori
/// all three) so they stay round. Uses a fixed number of draws from `rng`.
Eigen::Vector3d sample_shape_scale(ShapeKind kind, double size_mm, Rng& rng);

}  // namespace rdpn
