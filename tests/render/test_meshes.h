#pragma once
// Analytic test meshes (object frame, mm) and models made from them.
#include "render/models/object_db.h"

namespace rdpn::test {

/// Axis-aligned quad z = 0, x in [x0, x1], y in [y0, y1], as a grid of cells x cells quads
/// (rays hit triangles from both sides).
TriangleMesh make_quad(float x0, float y0, float x1, float y1, int cells = 4);
/// Closed axis-aligned box centred at the origin with the given full extents, each face a grid of
/// cells x cells quads (duplicate vertices along edges).
TriangleMesh make_box(float size_x, float size_y, float size_z, int cells = 4);
/// Closed UV sphere centred at the origin; vertices on the sphere (inscribed polyhedron).
TriangleMesh make_uv_sphere(float radius, int slices, int stacks);

/// An ObjectModel with computed info and `k` farthest-point anchors.
ObjectModel make_model(int obj_id, TriangleMesh mesh, int k);

}  // namespace rdpn::test
