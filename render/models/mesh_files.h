#pragma once
// Mesh files: reading CAD files into a TriangleMesh (mm) and writing BOP's PLY models. The PLY
// reader is ply_reader.h, assimp's import mesh_import.h, the writer ply_writer.cc.
#include <filesystem>
#include <string>

#include "render/geometry/mesh.h"

namespace rdpn {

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
