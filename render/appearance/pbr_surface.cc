// The surface at a ray hit (pbr_surface.h): interpolated normals, two-sided shading and the
// material's albedo source (mesh colours or texture, constant, procedural, image).
#include "render/appearance/pbr_surface.h"

#include <algorithm>

#include "render/appearance/procedural_texture.h"

namespace rdpn::pbr {

Surface surface_at(const SceneItem& item, const RayHit& hit, const Eigen::Vector3f& org,
                   const Eigen::Vector3f& dir, bool secondary) {
  const TriangleMesh& mesh = *item.mesh;
  const auto& face = mesh.faces[hit.triangle];
  const float w = 1.f - hit.bary_u - hit.bary_v, bu = hit.bary_u, bv = hit.bary_v;
  const Eigen::Vector3f& a = mesh.vertices_mm[face[0]];
  const Eigen::Vector3f& b = mesh.vertices_mm[face[1]];
  const Eigen::Vector3f& c = mesh.vertices_mm[face[2]];
  const Eigen::Vector3f ng_obj = (b - a).cross(c - a);
  Surface s;
  s.p = org + hit.depth_mm * dir;
  s.wo = -dir.normalized();
  s.ng = (item.normal_to_cam * ng_obj).normalized();
  if (mesh.has_normals()) {
    const Eigen::Vector3f n_obj =
        w * mesh.normals[face[0]] + bu * mesh.normals[face[1]] + bv * mesh.normals[face[2]];
    s.ns = (item.normal_to_cam * n_obj).normalized();
    if (!s.ns.allFinite()) s.ns = s.ng;
  } else {
    s.ns = s.ng;
  }
  if (!s.ng.allFinite()) s.ng = s.wo;  // degenerate triangle
  // Two-sided shading: the normals face the viewer.
  if (s.ng.dot(s.wo) < 0) s.ng = -s.ng;
  if (s.ns.dot(s.ng) < 0) s.ns = -s.ns;
  if (s.ns.dot(s.wo) < 1e-3f) s.ns = s.ng;

  const Material& m = item.material;
  Eigen::Vector3f base = m.base_color;
  switch (m.albedo) {
    case AlbedoSource::kMesh:
      if (item.texture) {
        const Eigen::Vector2f uv =
            w * mesh.uvs[face[0]] + bu * mesh.uvs[face[1]] + bv * mesh.uvs[face[2]];
        base = item.texture->sample(uv.x(), uv.y());
      } else if (item.linear_colors) {
        const auto& colors = *item.linear_colors;
        base = w * colors[face[0]] + bu * colors[face[1]] + bv * colors[face[2]];
      }
      base = base.cwiseProduct(m.tint);
      break;
    case AlbedoSource::kConstant:
      break;
    case AlbedoSource::kProcedural: {
      if (secondary) {
        base = 0.5f * (m.procedural.color_a + m.procedural.color_b);
        break;
      }
      const Eigen::Vector3f x_obj = w * a + bu * b + bv * c;
      base =
          evaluate(m.procedural, x_obj.cwiseProduct(item.scale), ng_obj.cwiseQuotient(item.scale));
      break;
    }
    case AlbedoSource::kImage: {
      const Eigen::Vector3f x = (w * a + bu * b + bv * c).cwiseProduct(item.scale);
      const Eigen::Vector3f n = ng_obj.cwiseQuotient(item.scale).cwiseAbs();
      int drop = 2;
      if (n.x() >= n.y() && n.x() >= n.z()) {
        drop = 0;
      } else if (n.y() >= n.z()) {
        drop = 1;
      }
      const float scale = m.image_scale_mm > 0 ? m.image_scale_mm : 1.f;
      if (m.image) base = m.image->sample(x((drop + 1) % 3) / scale, x((drop + 2) % 3) / scale);
      break;
    }
  }
  base = base.cwiseMax(0.f).cwiseMin(1.f);
  const float metallic = std::clamp(m.metallic, 0.f, 1.f);
  const float f0_dielectric = 0.08f * std::clamp(m.specular, 0.f, 1.f);
  s.diffuse = (1.f - metallic) * base;
  s.f0 = Eigen::Vector3f::Constant(f0_dielectric * (1.f - metallic)) + metallic * base;
  // Filament's F90: a surface without specular (F0 = 0) has no Fresnel reflection at all.
  s.f90 = std::clamp(50.f * s.f0.maxCoeff(), 0.f, 1.f);
  s.roughness = std::clamp(m.roughness, 0.045f, 1.f);
  s.alpha = s.roughness * s.roughness;
  s.emission = m.emission;
  return s;
}

}  // namespace rdpn::pbr
