// Binary little-endian PLY output, written atomically.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "render/models/mesh_files.h"
#include "render/util/atomic_file.h"
#include "render/util/error.h"

namespace rdpn {
namespace fs = std::filesystem;

namespace {

template <typename T>
void append_le(std::string& out, T value) {
  static_assert(std::is_trivially_copyable_v<T>);
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
  std::reverse(raw, raw + sizeof(T));
#endif
  out.append(raw, sizeof(T));
}

uint8_t to_8bit(float c) {
  if (!(c > 0.0f)) return 0;  // also NaN
  if (c >= 1.0f) return 255;
  return static_cast<uint8_t>(std::lround(255.0f * c));
}

// The texture as the header names it: its file name when it lies beside the PLY.
std::string texture_reference(const fs::path& ply, const fs::path& texture) {
  const fs::path folder = fs::absolute(ply).parent_path().lexically_normal();
  const fs::path absolute = fs::absolute(texture).lexically_normal();
  if (absolute.parent_path() == folder) return absolute.filename().string();
  return absolute.string();
}

}  // namespace

void write_ply(const fs::path& file, const TriangleMesh& mesh) {
  const size_t n = mesh.vertices_mm.size();
  const std::string name = file.string();
  RDPN_CHECK(mesh.normals.empty() || mesh.normals.size() == n) << name;
  RDPN_CHECK(mesh.colors.empty() || mesh.colors.size() == n) << name;
  RDPN_CHECK(mesh.uvs.empty() || mesh.uvs.size() == n) << name;
  for (const auto& face : mesh.faces) {
    for (uint32_t index : face) RDPN_CHECK(index < n) << name << ": face index " << index;
  }
  const std::string texture =
      mesh.texture.empty() ? std::string() : texture_reference(file, mesh.texture);
  if (texture.find('\n') != std::string::npos || texture.find('\r') != std::string::npos) {
    throw_input_error(name, "texture", "a texture path without line breaks", texture);
  }

  std::string out;
  out += "ply\nformat binary_little_endian 1.0\ncomment written by rdpn-render (lengths in mm)\n";
  if (!texture.empty()) out += "comment TextureFile " + texture + "\n";
  out += "element vertex " + std::to_string(n) + "\n";
  out += "property float x\nproperty float y\nproperty float z\n";
  if (mesh.has_normals()) out += "property float nx\nproperty float ny\nproperty float nz\n";
  if (mesh.has_colors()) {
    out += "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n";
  }
  if (mesh.has_uvs()) out += "property float texture_u\nproperty float texture_v\n";
  out += "element face " + std::to_string(mesh.faces.size()) + "\n";
  out += "property list uchar int vertex_indices\nend_header\n";

  const size_t vertex_bytes =
      12 + (mesh.has_normals() ? 12 : 0) + (mesh.has_colors() ? 4 : 0) + (mesh.has_uvs() ? 8 : 0);
  out.reserve(out.size() + n * vertex_bytes + mesh.faces.size() * 13);
  for (size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) append_le<float>(out, mesh.vertices_mm[i][k]);
    if (mesh.has_normals()) {
      for (int k = 0; k < 3; ++k) append_le<float>(out, mesh.normals[i][k]);
    }
    if (mesh.has_colors()) {
      for (int k = 0; k < 3; ++k) append_le<uint8_t>(out, to_8bit(mesh.colors[i][k]));
      append_le<uint8_t>(out, 255);
    }
    if (mesh.has_uvs()) {
      append_le<float>(out, mesh.uvs[i].x());
      append_le<float>(out, mesh.uvs[i].y());
    }
  }
  for (const auto& face : mesh.faces) {
    append_le<uint8_t>(out, 3);
    for (uint32_t index : face) append_le<int32_t>(out, static_cast<int32_t>(index));
  }
  write_file_atomic(file, out);
}

}  // namespace rdpn
