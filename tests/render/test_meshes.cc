#include "tests/render/test_meshes.h"

#include <cmath>

namespace rdpn::test {

TriangleMesh make_quad(float x0, float y0, float x1, float y1, int cells) {
  TriangleMesh mesh;
  for (int j = 0; j <= cells; ++j) {
    for (int i = 0; i <= cells; ++i) {
      // Corners exactly at the given bounds; inner grid points in between.
      const float x = i == cells ? x1 : x0 + (x1 - x0) * i / cells;
      const float y = j == cells ? y1 : y0 + (y1 - y0) * j / cells;
      mesh.vertices_mm.emplace_back(x, y, 0.f);
    }
  }
  auto at = [cells](int i, int j) { return static_cast<uint32_t>(j * (cells + 1) + i); };
  for (int j = 0; j < cells; ++j) {
    for (int i = 0; i < cells; ++i) {
      mesh.faces.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      mesh.faces.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  }
  return mesh;
}

TriangleMesh make_box(float size_x, float size_y, float size_z, int cells) {
  TriangleMesh mesh;
  const Eigen::Vector3f half(size_x / 2, size_y / 2, size_z / 2);
  // Each face is a grid of cells x cells quads, spanned by two axes of the box, wound so that
  // (a x b) points outward.
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {-1, 1}) {
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      const uint32_t base = static_cast<uint32_t>(mesh.vertices_mm.size());
      for (int j = 0; j <= cells; ++j) {
        for (int i = 0; i <= cells; ++i) {
          Eigen::Vector3f p;
          p(axis) = sign * half(axis);
          p(a) = -half(a) + 2 * half(a) * i / cells;
          p(b) = -half(b) + 2 * half(b) * j / cells;
          mesh.vertices_mm.push_back(p);
        }
      }
      auto at = [base, cells](int i, int j) {
        return base + static_cast<uint32_t>(j * (cells + 1) + i);
      };
      for (int j = 0; j < cells; ++j) {
        for (int i = 0; i < cells; ++i) {
          if (sign > 0) {
            mesh.faces.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
            mesh.faces.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
          } else {
            mesh.faces.push_back({at(i, j), at(i + 1, j + 1), at(i + 1, j)});
            mesh.faces.push_back({at(i, j), at(i, j + 1), at(i + 1, j + 1)});
          }
        }
      }
    }
  }
  return mesh;
}

TriangleMesh make_uv_sphere(float radius, int slices, int stacks) {
  TriangleMesh mesh;
  mesh.vertices_mm.emplace_back(0.f, 0.f, radius);
  for (int stack = 1; stack < stacks; ++stack) {
    const double theta = M_PI * stack / stacks;
    for (int slice = 0; slice < slices; ++slice) {
      const double phi = 2 * M_PI * slice / slices;
      mesh.vertices_mm.emplace_back(static_cast<float>(radius * std::sin(theta) * std::cos(phi)),
                                    static_cast<float>(radius * std::sin(theta) * std::sin(phi)),
                                    static_cast<float>(radius * std::cos(theta)));
    }
  }
  mesh.vertices_mm.emplace_back(0.f, 0.f, -radius);
  const uint32_t south = static_cast<uint32_t>(mesh.vertices_mm.size() - 1);
  auto ring = [slices](int stack, int slice) {
    return static_cast<uint32_t>(1 + (stack - 1) * slices + (slice % slices));
  };
  for (int slice = 0; slice < slices; ++slice) {
    mesh.faces.push_back({0, ring(1, slice), ring(1, slice + 1)});
    mesh.faces.push_back({south, ring(stacks - 1, slice + 1), ring(stacks - 1, slice)});
  }
  for (int stack = 1; stack < stacks - 1; ++stack) {
    for (int slice = 0; slice < slices; ++slice) {
      mesh.faces.push_back(
          {ring(stack, slice), ring(stack + 1, slice), ring(stack + 1, slice + 1)});
      mesh.faces.push_back(
          {ring(stack, slice), ring(stack + 1, slice + 1), ring(stack, slice + 1)});
    }
  }
  return mesh;
}

ObjectModel make_model(int obj_id, TriangleMesh mesh, int k) {
  ObjectModel model;
  model.obj_id = obj_id;
  model.info = compute_model_info(mesh);
  model.anchors = AnchorSet(
      farthest_point_anchors(mesh.vertices_mm, model.info.bbox_centre_mm().cast<float>(), k));
  model.mesh = std::move(mesh);
  return model;
}

}  // namespace rdpn::test
