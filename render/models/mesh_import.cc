// Mesh import (import_mesh, mesh_files.h): units, the finishing steps shared by both readers,
// the assimp reader (mesh_import.h), and the choice between it and the PLY reader (ply_reader.h).
#include "render/models/mesh_import.h"

#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "render/models/ascii_case.h"
#include "render/models/glb_header_check.h"
#include "render/models/mesh_files.h"
#include "render/models/ply_reader.h"
#include "render/util/error.h"

namespace rdpn {
namespace fs = std::filesystem;

LengthUnit parse_length_unit(const std::string& text, const std::string& where) {
  if (text == "mm") return LengthUnit::kMillimetre;
  if (text == "cm") return LengthUnit::kCentimetre;
  if (text == "m") return LengthUnit::kMetre;
  throw_input_error(where, "unit", "mm, cm or m", "\"" + text + "\"");
}

namespace {

float millimetres_per_unit(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::kMillimetre:
      return 1.0f;
    case LengthUnit::kCentimetre:
      return 10.0f;
    case LengthUnit::kMetre:
      return 1000.0f;
  }
  RDPN_CHECK(false) << "unknown LengthUnit " << static_cast<int>(unit);
  return 1.0f;
}

// ------------------------------------------------------------------------------------------
// Shared finishing steps.

void compute_smooth_normals(TriangleMesh& mesh) {
  std::vector<Eigen::Vector3f> sums(mesh.vertices_mm.size(), Eigen::Vector3f::Zero());
  for (const auto& face : mesh.faces) {
    const Eigen::Vector3f& a = mesh.vertices_mm[face[0]];
    const Eigen::Vector3f& b = mesh.vertices_mm[face[1]];
    const Eigen::Vector3f& c = mesh.vertices_mm[face[2]];
    const Eigen::Vector3f area_normal = (b - a).cross(c - a);  // |n| = 2 * area
    for (uint32_t index : face) sums[index] += area_normal;
  }
  mesh.normals.resize(sums.size());
  for (size_t i = 0; i < sums.size(); ++i) {
    const float length = sums[i].norm();
    mesh.normals[i] = length > 0 && std::isfinite(length) ? Eigen::Vector3f(sums[i] / length)
                                                          : Eigen::Vector3f(0, 0, 1);
  }
}

}  // namespace

void finish_mesh(TriangleMesh& mesh, const fs::path& file, LengthUnit unit) {
  const std::string name = file.string();
  if (mesh.vertices_mm.empty()) throw_input_error(name, "vertices", "at least 3 vertices", "none");
  if (mesh.faces.empty()) throw_input_error(name, "faces", "at least one face", "none");
  const size_t vertex_count = mesh.vertices_mm.size();
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    for (uint32_t index : mesh.faces[f]) {
      if (index >= vertex_count) {
        throw_input_error(name, "face " + std::to_string(f),
                          "vertex indices in 0.." + std::to_string(vertex_count - 1),
                          std::to_string(index));
      }
    }
  }
  const float scale = millimetres_per_unit(unit);
  for (size_t i = 0; i < vertex_count; ++i) {
    Eigen::Vector3f& v = mesh.vertices_mm[i];
    if (!v.allFinite()) {
      std::ostringstream found;
      found << v.x() << " " << v.y() << " " << v.z();
      throw_input_error(name, "vertex " + std::to_string(i), "finite coordinates", found.str());
    }
    if (scale != 1.0f) {
      v *= scale;
      if (!v.allFinite()) {
        throw_input_error(name, "vertex " + std::to_string(i),
                          "coordinates that stay finite in millimetres", "an overflow");
      }
    }
  }
  for (auto& c : mesh.colors) c = c.cwiseMax(0.0f).cwiseMin(1.0f);
  bool normals_usable = mesh.normals.size() == vertex_count;
  for (size_t i = 0; normals_usable && i < vertex_count; ++i) {
    Eigen::Vector3f& n = mesh.normals[i];
    const float length = n.norm();
    if (!std::isfinite(length) || length == 0.0f) {
      normals_usable = false;
    } else if (std::abs(length - 1.0f) > 1e-3f) {
      n /= length;  // unit-length normals are kept bit for bit
    }
  }
  if (!normals_usable) compute_smooth_normals(mesh);
}

namespace {

// ------------------------------------------------------------------------------------------
// assimp.

struct AssimpMerge {
  const aiScene* scene = nullptr;
  TriangleMesh mesh;
  bool any_vertex_colors = false;
  bool all_normals = true;
  bool any_uvs = false;
  // Per merged vertex: where it came from, to fill colours from materials afterwards.
  std::vector<std::pair<unsigned, unsigned>> vertex_source;  // (mesh index, vertex index)
  std::string texture;  // first diffuse texture as the file names it
};

void merge_node(AssimpMerge& merge, const aiNode* node, const aiMatrix4x4& parent) {
  const aiMatrix4x4 transform = parent * node->mTransformation;
  aiMatrix3x3 normal_matrix(transform);
  normal_matrix.Inverse().Transpose();
  for (unsigned m = 0; m < node->mNumMeshes; ++m) {
    const aiMesh* source = merge.scene->mMeshes[node->mMeshes[m]];
    if (!(source->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    const uint32_t base = static_cast<uint32_t>(merge.mesh.vertices_mm.size());
    for (unsigned i = 0; i < source->mNumVertices; ++i) {
      const aiVector3D p = transform * source->mVertices[i];
      merge.mesh.vertices_mm.emplace_back(p.x, p.y, p.z);
      if (source->HasNormals()) {
        aiVector3D n = normal_matrix * source->mNormals[i];
        merge.mesh.normals.emplace_back(n.x, n.y, n.z);
      } else {
        merge.mesh.normals.emplace_back(0.0f, 0.0f, 0.0f);
      }
      if (source->HasVertexColors(0)) {
        const aiColor4D& c = source->mColors[0][i];
        merge.mesh.colors.emplace_back(c.r, c.g, c.b);
      } else {
        merge.mesh.colors.emplace_back(-1.0f, -1.0f, -1.0f);  // filled below
      }
      if (source->HasTextureCoords(0)) {
        const aiVector3D& t = source->mTextureCoords[0][i];
        merge.mesh.uvs.emplace_back(t.x, t.y);
      } else {
        merge.mesh.uvs.emplace_back(0.0f, 0.0f);
      }
      merge.vertex_source.emplace_back(node->mMeshes[m], i);
    }
    merge.all_normals = merge.all_normals && source->HasNormals();
    merge.any_vertex_colors = merge.any_vertex_colors || source->HasVertexColors(0);
    merge.any_uvs = merge.any_uvs || source->HasTextureCoords(0);
    for (unsigned f = 0; f < source->mNumFaces; ++f) {
      const aiFace& face = source->mFaces[f];
      if (face.mNumIndices != 3) continue;
      merge.mesh.faces.push_back(
          {base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]});
    }
    if (merge.texture.empty() && source->mMaterialIndex < merge.scene->mNumMaterials) {
      const aiMaterial* material = merge.scene->mMaterials[source->mMaterialIndex];
      aiString path;
      if (material->GetTexture(aiTextureType_DIFFUSE, 0, &path) == AI_SUCCESS ||
          material->GetTexture(aiTextureType_BASE_COLOR, 0, &path) == AI_SUCCESS) {
        merge.texture = path.C_Str();
      }
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c)
    merge_node(merge, node->mChildren[c], transform);
}

// The material's diffuse (or base) colour, if it is not assimp's made-up default material.
std::optional<Eigen::Vector3f> material_color(const aiScene* scene, unsigned mesh_index) {
  const aiMesh* mesh = scene->mMeshes[mesh_index];
  if (mesh->mMaterialIndex >= scene->mNumMaterials) return std::nullopt;
  const aiMaterial* material = scene->mMaterials[mesh->mMaterialIndex];
  aiString material_name;
  if (material->Get(AI_MATKEY_NAME, material_name) == AI_SUCCESS &&
      std::string(material_name.C_Str()) == AI_DEFAULT_MATERIAL_NAME) {
    return std::nullopt;
  }
  aiColor4D color;
  if (material->Get(AI_MATKEY_BASE_COLOR, color) == AI_SUCCESS ||
      material->Get(AI_MATKEY_COLOR_DIFFUSE, color) == AI_SUCCESS) {
    return Eigen::Vector3f(color.r, color.g, color.b);
  }
  return std::nullopt;
}

std::string encode_embedded_texture(const aiTexture* texture, const std::string& name) {
  if (texture->mHeight == 0) {
    return std::string(reinterpret_cast<const char*>(texture->pcData), texture->mWidth);
  }
  cv::Mat bgra(static_cast<int>(texture->mHeight), static_cast<int>(texture->mWidth), CV_8UC4);
  for (unsigned y = 0; y < texture->mHeight; ++y) {
    for (unsigned x = 0; x < texture->mWidth; ++x) {
      const aiTexel& t = texture->pcData[y * texture->mWidth + x];
      bgra.at<cv::Vec4b>(static_cast<int>(y), static_cast<int>(x)) = {t.b, t.g, t.r, t.a};
    }
  }
  std::vector<uchar> png;
  if (!cv::imencode(".png", bgra, png)) {
    throw_input_error(name, "embedded texture", "an encodable image", "an encoding failure");
  }
  return std::string(png.begin(), png.end());
}
}  // namespace

TriangleMesh import_with_assimp(const fs::path& file) {
  const std::string name = file.string();
  Assimp::Importer importer;
  unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  if (lowercase_ascii(file.extension().string()) == ".stl") {
    // STL has facet normals only: drop them so that shared corners join, then smooth.
    importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS);
    flags |= aiProcess_RemoveComponent;
  }
  check_glb_header(file);  // before assimp allocates what a GLB header claims
  const aiScene* scene = importer.ReadFile(name, flags);
  if (!scene || !scene->mRootNode) {
    const std::string message = importer.GetErrorString();
    throw_input_error(name, "", "a readable mesh file (PLY, OBJ, glTF/GLB, STL)",
                      message.empty() ? "an unreadable file" : message);
  }
  AssimpMerge merge;
  merge.scene = scene;
  merge_node(merge, scene->mRootNode, aiMatrix4x4());
  TriangleMesh& mesh = merge.mesh;
  if (!merge.all_normals) mesh.normals.clear();
  if (!merge.any_uvs) mesh.uvs.clear();

  if (!merge.texture.empty()) {
    if (const aiTexture* embedded = scene->GetEmbeddedTexture(merge.texture.c_str())) {
      mesh.embedded_texture = encode_embedded_texture(embedded, name);
    } else {
      std::replace(merge.texture.begin(), merge.texture.end(), '\\', '/');
      fs::path texture = merge.texture;
      if (texture.is_relative()) texture = fs::absolute(file).parent_path() / texture;
      texture = texture.lexically_normal();
      if (!fs::exists(texture)) {
        throw_input_error(name, "diffuse texture", "an existing texture image",
                          texture.string() + " (no such file)");
      }
      mesh.texture = texture;
    }
  }

  // Colours: vertex colours where the file has them; otherwise the material's colour when the
  // mesh has neither vertex colours nor a texture but named materials carry colours.
  bool use_material_colors = false;
  if (!merge.any_vertex_colors && !mesh.has_texture()) {
    for (unsigned m = 0; m < scene->mNumMeshes && !use_material_colors; ++m) {
      use_material_colors = material_color(scene, m).has_value();
    }
  }
  if (merge.any_vertex_colors || use_material_colors) {
    for (size_t i = 0; i < mesh.colors.size(); ++i) {
      if (mesh.colors[i].x() >= 0.0f) continue;
      const auto color = material_color(scene, merge.vertex_source[i].first);
      mesh.colors[i] = color ? *color : Eigen::Vector3f(1.0f, 1.0f, 1.0f);
    }
  } else {
    mesh.colors.clear();
  }
  return mesh;
}

TriangleMesh import_mesh(const fs::path& file, LengthUnit unit) {
  const std::string name = file.string();
  std::error_code error;
  if (!fs::exists(file, error))
    throw_input_error(name, "", "an existing mesh file", "no such file");
  if (fs::is_directory(file, error)) throw_input_error(name, "", "a mesh file", "a folder");
  TriangleMesh mesh = looks_like_ply(file) ? read_ply(file) : import_with_assimp(file);
  finish_mesh(mesh, file, unit);
  return mesh;
}

}  // namespace rdpn
