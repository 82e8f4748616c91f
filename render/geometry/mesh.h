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

enum class LengthUnit { kMillimetre, kCentimetre, kMetre };

/// Parses "mm", "cm" or "m"; throws rdpn::Error naming `where` otherwise.
LengthUnit parse_length_unit(const std::string& text, const std::string& where);

/// Imports PLY, OBJ, glTF/GLB or STL, merging all meshes of the file into one (node transforms
/// applied), converting lengths to millimetres from `unit`. Keeps vertex colours, UVs (as the
/// file has them after assimp's conventions: v = 0 at the image bottom) and the first diffuse
/// texture, computes smooth (area-weighted) normals where the file has none.
/// PLY files are read by a dedicated reader (ascii, binary little/big endian) that keeps the
/// file's vertex list as it is (same count, same order: BOP tools index it); polygons are
/// triangulated as fans; "comment TextureFile NAME" gives the texture. Other formats go through
/// assimp (triangulated, identical vertices joined; STL facet normals are replaced by smooth
/// ones). Throws rdpn::Error naming the file for a missing, unreadable or corrupt file, no faces,
/// non-finite vertices or a face index out of range.
TriangleMesh import_mesh(const std::filesystem::path& file,
                         LengthUnit unit = LengthUnit::kMillimetre);

/// Writes a binary little-endian PLY (x y z [nx ny nz] [red green blue alpha] [texture_u
/// texture_v], each group only when the mesh has it; faces as uchar-int "vertex_indices" lists)
/// atomically. Colours are written as 8-bit values round(255 * c) (alpha 255), the convention of
/// BOP model files. A texture is named by "comment TextureFile": its file name when it lies in
/// the PLY's folder, otherwise its absolute path. import_mesh reads the file back with identical
/// vertices (bit-exact), faces, normals and UVs.
void write_ply(const std::filesystem::path& file, const TriangleMesh& mesh);

}  // namespace rdpn
