#pragma once
// A triangle mesh in its object frame, as the renderer and the object database use it.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace rdpn {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices_mm;    // object frame, millimetres
  std::vector<std::array<uint32_t, 3>> faces;  // counter-clockwise seen from outside
  std::vector<Eigen::Vector3f> normals;        // per vertex, unit length; empty if none
  std::vector<Eigen::Vector3f>
      colors;  // per vertex RGB in [0, 1] (8-bit file value / 255); empty if none
  std::vector<Eigen::Vector2f> uvs;  // per vertex texture coordinates; empty if none
  std::filesystem::path texture;     // texture image (absolute path); empty if none
  // Encoded image file (PNG/JPEG bytes) of a texture embedded in the model file (GLB); then
  // `texture` is empty. ObjectDb::save writes it beside the model and sets the path.
  std::string embedded_texture;

  bool has_normals() const { return !normals.empty(); }
  bool has_colors() const { return !colors.empty(); }
  bool has_uvs() const { return !uvs.empty(); }
  bool has_texture() const { return !texture.empty() || !embedded_texture.empty(); }
};

}  // namespace rdpn
