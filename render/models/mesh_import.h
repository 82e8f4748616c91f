#pragma once
// Internal to render/models: the pieces of import_mesh (declared, with its contract, in
// mesh_files.h; defined in mesh_import.cc). A file is read either by the PLY reader
// (ply_reader.h) or by assimp (OBJ, glTF/GLB, STL, ...), in the file's own length unit; then
// finish_mesh validates it and converts it to millimetres.
#include <filesystem>

#include "render/models/mesh_files.h"

namespace rdpn {

/// The mesh of a file assimp reads, all of its meshes merged into one (node transforms applied),
/// triangulated, identical vertices joined; in the file's unit, not yet validated. Keeps vertex
/// colours (else named materials' colours), UVs, normals when every mesh has them (none for STL),
/// and the first diffuse texture (a file next to the mesh, or an embedded image as PNG or its
/// own encoding). Throws rdpn::Error naming the file when assimp cannot read it or the texture
/// does not exist.
TriangleMesh import_with_assimp(const std::filesystem::path& file);

/// Validates and completes a parsed mesh: at least one face and a vertex, finite vertices,
/// indices in range; vertices scaled from `unit` to mm, colours clamped to [0, 1], normals made
/// unit (kept bit for bit when already unit) or, when missing or unusable, smooth area-weighted
/// ones. Throws rdpn::Error naming `file`.
void finish_mesh(TriangleMesh& mesh, const std::filesystem::path& file, LengthUnit unit);

}  // namespace rdpn
