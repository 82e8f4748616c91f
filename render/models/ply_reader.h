#pragma once
// Internal to render/models: the PLY reader of import_mesh (mesh_files.h). It keeps the
// file's vertex list as it is (same count, same order: BOP tools index it): ascii, binary little
// and big endian; vertex x y z, nx ny nz, red green blue (8-bit or float), texture u v (s t);
// polygons triangulated as fans; "comment TextureFile NAME" gives the texture (relative to the
// PLY's folder).
#include <filesystem>

#include "render/models/mesh_files.h"

namespace rdpn {

/// The mesh of a PLY file in the file's own length unit, not yet validated: import_mesh converts
/// it to mm, checks it and completes the normals (finish_mesh, mesh_import.h). Throws rdpn::Error
/// naming the file for an unreadable or corrupt file (header, truncated body, bad values) or a
/// texture that does not exist.
TriangleMesh read_ply(const std::filesystem::path& file);

/// True when `file` is a PLY: its extension is .ply (any case) or it starts with "ply" and a
/// line break.
bool looks_like_ply(const std::filesystem::path& file);

}  // namespace rdpn
