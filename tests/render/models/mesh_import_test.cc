// Mesh import (PLY reader, assimp formats), units, write_ply round trips and input errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "render/models/mesh_files.h"
#include "render/util/error.h"
#include "tests/render/error_of.h"
#include "tests/render/test_paths.h"

namespace rdpn {
namespace {
namespace fs = std::filesystem;
using test::expect_error;
using test::write_text;

template <typename T>
void append(std::string& out, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  out.append(raw, sizeof(T));
}

template <typename T>
void append_big_endian(std::string& out, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  std::reverse(raw, raw + sizeof(T));
  out.append(raw, sizeof(T));
}

std::string base64(const std::string& bytes) {
  static const char* kTable = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v =
        (uint8_t(bytes[i]) << 16) | (uint8_t(bytes[i + 1]) << 8) | uint8_t(bytes[i + 2]);
    for (int k = 3; k >= 0; --k) out += kTable[(v >> (6 * k)) & 63];
  }
  if (i + 1 == bytes.size()) {
    const uint32_t v = uint8_t(bytes[i]) << 16;
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const uint32_t v = (uint8_t(bytes[i]) << 16) | (uint8_t(bytes[i + 1]) << 8);
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += kTable[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

bool bit_equal(float a, float b) {
  return std::memcmp(&a, &b, sizeof(float)) == 0;
}

const char* kAsciiPly =
    "ply\n"
    "format ascii 1.0\n"
    "comment a quad and a triangle\n"
    "element vertex 5\n"
    "property float x\nproperty float y\nproperty float z\n"
    "property float nx\nproperty float ny\nproperty float nz\n"
    "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n"
    "property float texture_u\nproperty float texture_v\n"
    "element face 2\n"
    "property list uchar int vertex_indices\n"
    "end_header\n"
    "0 0 0 0 0 1 255 0 0 255 0 0\n"
    "10 0 0 0 0 1 0 255 0 255 1 0\n"
    "10 10 0 0 0 1 0 0 255 255 1 1\n"
    "0 10 0 0 0 1 128 64 32 255 0 1\n"
    "5 5 0.125 0 0 1 1 2 3 255 0.5 0.5\n"
    "4 0 1 2 3\n"
    "3 0 1 4\n";

TEST(MeshImport, ParsesLengthUnits) {
  EXPECT_EQ(parse_length_unit("mm", "test"), LengthUnit::kMillimetre);
  EXPECT_EQ(parse_length_unit("cm", "test"), LengthUnit::kCentimetre);
  EXPECT_EQ(parse_length_unit("m", "test"), LengthUnit::kMetre);
  expect_error([] { parse_length_unit("inch", "--units"); }, {"--units", "mm, cm or m", "inch"});
}

TEST(MeshImport, AsciiPlyKeepsVertexListAndTriangulates) {
  const fs::path dir = test::fresh_temp_dir();
  write_text(dir / "quad.ply", kAsciiPly);
  const TriangleMesh mesh = import_mesh(dir / "quad.ply");
  ASSERT_EQ(mesh.vertices_mm.size(), 5u);
  ASSERT_EQ(mesh.faces.size(), 3u);  // the quad as a fan of two triangles, plus one
  EXPECT_EQ(mesh.faces[0], (std::array<uint32_t, 3>{0, 1, 2}));
  EXPECT_EQ(mesh.faces[1], (std::array<uint32_t, 3>{0, 2, 3}));
  EXPECT_EQ(mesh.faces[2], (std::array<uint32_t, 3>{0, 1, 4}));
  EXPECT_EQ(mesh.vertices_mm[1], Eigen::Vector3f(10, 0, 0));
  EXPECT_EQ(mesh.vertices_mm[4], Eigen::Vector3f(5, 5, 0.125f));
  ASSERT_TRUE(mesh.has_colors());
  EXPECT_EQ(mesh.colors[0], Eigen::Vector3f(1, 0, 0));
  EXPECT_FLOAT_EQ(mesh.colors[3].x(), 128.0f / 255.0f);
  EXPECT_FLOAT_EQ(mesh.colors[3].y(), 64.0f / 255.0f);
  EXPECT_FLOAT_EQ(mesh.colors[3].z(), 32.0f / 255.0f);
  ASSERT_TRUE(mesh.has_uvs());
  EXPECT_EQ(mesh.uvs[2], Eigen::Vector2f(1, 1));
  EXPECT_EQ(mesh.uvs[4], Eigen::Vector2f(0.5f, 0.5f));
  ASSERT_TRUE(mesh.has_normals());
  EXPECT_EQ(mesh.normals[0], Eigen::Vector3f(0, 0, 1));
  EXPECT_TRUE(mesh.texture.empty());
}

TEST(MeshImport, BinaryPlyLittleAndBigEndian) {
  const fs::path dir = test::fresh_temp_dir();
  const float positions[4][3] = {{0.1f, -2.5f, 3.0f}, {1e-3f, 7.25f, -8.0f}, {4, 4, 4}, {-1, 0, 2}};
  for (const bool big : {false, true}) {
    std::string ply = std::string("ply\nformat ") +
                      (big ? "binary_big_endian" : "binary_little_endian") +
                      " 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                      "property float z\nproperty uchar red\nproperty uchar green\n"
                      "property uchar blue\nproperty double quality\nelement face 2\n"
                      "property list uchar uint vertex_index\nproperty uchar flags\nend_header\n";
    for (int i = 0; i < 4; ++i) {
      for (float p : positions[i]) big ? append_big_endian(ply, p) : append(ply, p);
      ply += static_cast<char>(10 * i);
      ply += static_cast<char>(20 * i);
      ply += static_cast<char>(255);
      big ? append_big_endian(ply, 0.5) : append(ply, 0.5);
    }
    for (const uint32_t face : {0u, 1u}) {
      ply += static_cast<char>(3);
      for (uint32_t index : {face, face + 1, face + 2}) {
        big ? append_big_endian(ply, index) : append(ply, index);
      }
      ply += static_cast<char>(7);
    }
    const fs::path file = dir / (big ? "big.ply" : "little.ply");
    write_text(file, ply);
    const TriangleMesh mesh = import_mesh(file);
    ASSERT_EQ(mesh.vertices_mm.size(), 4u) << file;
    ASSERT_EQ(mesh.faces.size(), 2u) << file;
    EXPECT_EQ(mesh.faces[1], (std::array<uint32_t, 3>{1, 2, 3}));
    for (int i = 0; i < 4; ++i) {
      for (int k = 0; k < 3; ++k) EXPECT_TRUE(bit_equal(mesh.vertices_mm[i][k], positions[i][k]));
    }
    ASSERT_TRUE(mesh.has_colors());
    EXPECT_FLOAT_EQ(mesh.colors[2].x(), 20.0f / 255.0f);
    EXPECT_FLOAT_EQ(mesh.colors[2].y(), 40.0f / 255.0f);
    EXPECT_EQ(mesh.colors[2].z(), 1.0f);
    EXPECT_FALSE(mesh.has_uvs());
    ASSERT_TRUE(mesh.has_normals());  // computed: the file has none
    for (const auto& n : mesh.normals) EXPECT_NEAR(n.norm(), 1.0f, 1e-5f);
  }
}

TEST(MeshImport, PlyWithoutNormalsGetsOutwardSmoothNormals) {
  const fs::path dir = test::fresh_temp_dir();
  // A tetrahedron, faces counter-clockwise seen from outside.
  write_text(dir / "tetra.ply",
             "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
             "property float z\nelement face 4\nproperty list uchar int vertex_indices\n"
             "end_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  const TriangleMesh mesh = import_mesh(dir / "tetra.ply");
  ASSERT_EQ(mesh.normals.size(), 4u);
  const Eigen::Vector3f centroid(0.25f, 0.25f, 0.25f);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(mesh.normals[i].norm(), 1.0f, 1e-6f);
    EXPECT_GT(mesh.normals[i].dot(mesh.vertices_mm[i] - centroid), 0.0f) << "vertex " << i;
  }
  EXPECT_FALSE(mesh.has_colors());
}

TEST(MeshImport, UnitsConvertToMillimetres) {
  const fs::path dir = test::fresh_temp_dir();
  write_text(dir / "quad.ply", kAsciiPly);
  const TriangleMesh mm = import_mesh(dir / "quad.ply");
  const TriangleMesh m = import_mesh(dir / "quad.ply", LengthUnit::kMetre);
  const TriangleMesh cm = import_mesh(dir / "quad.ply", LengthUnit::kCentimetre);
  for (size_t i = 0; i < mm.vertices_mm.size(); ++i) {
    EXPECT_EQ(m.vertices_mm[i], Eigen::Vector3f(mm.vertices_mm[i] * 1000.0f));
    EXPECT_EQ(cm.vertices_mm[i], Eigen::Vector3f(mm.vertices_mm[i] * 10.0f));
  }
  EXPECT_EQ(m.vertices_mm[4], Eigen::Vector3f(5000, 5000, 125));
  EXPECT_EQ(m.faces, mm.faces);
  EXPECT_EQ(m.normals, mm.normals);  // directions do not scale
}

TEST(MeshImport, PlyTextureFileComment) {
  const fs::path dir = test::fresh_temp_dir();
  cv::imwrite((dir / "skin.png").string(), cv::Mat(4, 4, CV_8UC3, cv::Scalar(0, 128, 255)));
  std::string ply = kAsciiPly;
  ply.insert(ply.find("element vertex"), "comment TextureFile skin.png\n");
  write_text(dir / "textured.ply", ply);
  const TriangleMesh mesh = import_mesh(dir / "textured.ply");
  EXPECT_EQ(mesh.texture, fs::absolute(dir / "skin.png").lexically_normal());
  EXPECT_TRUE(mesh.texture.is_absolute());
}

TEST(MeshImport, ObjWithTextureAndUvs) {
  const fs::path dir = test::fresh_temp_dir();
  cv::Mat texture(8, 8, CV_8UC3, cv::Scalar(10, 20, 30));
  ASSERT_TRUE(cv::imwrite((dir / "checker.png").string(), texture));
  write_text(dir / "box.mtl", "newmtl skin\nKd 1 1 1\nmap_Kd checker.png\n");
  write_text(dir / "box.obj",
             "mtllib box.mtl\n"
             "v 0 0 0\nv 2 0 0\nv 2 3 0\nv 0 3 0\n"
             "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
             "usemtl skin\n"
             "f 1/1 2/2 3/3 4/4\n");
  const TriangleMesh mesh = import_mesh(dir / "box.obj");
  ASSERT_EQ(mesh.vertices_mm.size(), 4u);
  ASSERT_EQ(mesh.faces.size(), 2u);
  ASSERT_TRUE(mesh.has_uvs());
  EXPECT_EQ(mesh.texture, fs::absolute(dir / "checker.png").lexically_normal());
  // Each position keeps its own texture coordinate (u = x / 2, v = y / 3).
  for (size_t i = 0; i < mesh.vertices_mm.size(); ++i) {
    const Eigen::Vector3f& p = mesh.vertices_mm[i];
    EXPECT_FLOAT_EQ(mesh.uvs[i].x(), p.x() / 2.0f) << i;
    EXPECT_FLOAT_EQ(mesh.uvs[i].y(), p.y() / 3.0f) << i;
  }
  ASSERT_TRUE(mesh.has_normals());
  for (const auto& n : mesh.normals) EXPECT_NEAR(std::abs(n.z()), 1.0f, 1e-6f);
  EXPECT_FALSE(mesh.has_colors());  // textured: no per-vertex colours made up
}

TEST(MeshImport, ObjMergesObjectsAndKeepsVertexColours) {
  const fs::path dir = test::fresh_temp_dir();
  write_text(dir / "two.obj",
             "o first\nv 0 0 0 1 0 0\nv 1 0 0 1 0 0\nv 0 1 0 1 0 0\nf 1 2 3\n"
             "o second\nv 5 0 0 0 0 1\nv 6 0 0 0 0 1\nv 5 1 0 0 0 1\nf 4 5 6\n");
  const TriangleMesh mesh = import_mesh(dir / "two.obj");
  ASSERT_EQ(mesh.vertices_mm.size(), 6u);
  ASSERT_EQ(mesh.faces.size(), 2u);
  ASSERT_TRUE(mesh.has_colors());
  for (const auto& face : mesh.faces) {
    const Eigen::Vector3f& first = mesh.vertices_mm[face[0]];
    const Eigen::Vector3f expected =
        first.x() < 2.5f ? Eigen::Vector3f(1, 0, 0) : Eigen::Vector3f(0, 0, 1);
    for (uint32_t index : face) EXPECT_EQ(mesh.colors[index], expected);
  }
}

TEST(MeshImport, AsciiStlJoinsCornersAndSmoothsNormals) {
  const fs::path dir = test::fresh_temp_dir();
  write_text(dir / "two.stl",
             "solid two\n"
             "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\n"
             "endloop\nendfacet\n"
             "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 1 0\nvertex 0 1 0\n"
             "endloop\nendfacet\n"
             "endsolid two\n");
  const TriangleMesh mesh = import_mesh(dir / "two.stl", LengthUnit::kCentimetre);
  EXPECT_EQ(mesh.vertices_mm.size(), 4u);  // shared corners joined
  ASSERT_EQ(mesh.faces.size(), 2u);
  Eigen::Vector3f hi = Eigen::Vector3f::Zero();
  for (const auto& v : mesh.vertices_mm) hi = hi.cwiseMax(v);
  EXPECT_EQ(hi, Eigen::Vector3f(10, 10, 0));  // cm -> mm
  ASSERT_TRUE(mesh.has_normals());
  for (const auto& n : mesh.normals) EXPECT_NEAR(n.z(), 1.0f, 1e-6f);
}

TEST(MeshImport, GltfEmbeddedBufferWithNodeTransform) {
  const fs::path dir = test::fresh_temp_dir();
  std::string buffer;
  const float positions[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  const float colors[4][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.5f, 0.5f, 0.5f}};
  const float uvs[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (const auto& p : positions)
    for (float x : p) append(buffer, x);
  for (const auto& c : colors)
    for (float x : c) append(buffer, x);
  for (const auto& t : uvs)
    for (float x : t) append(buffer, x);
  for (uint16_t index : {0, 1, 2, 0, 2, 3}) append(buffer, index);
  ASSERT_EQ(buffer.size(), 140u);
  const std::string gltf = R"({
    "asset": {"version": "2.0"},
    "scene": 0,
    "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0, "translation": [10, 20, 30]}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "COLOR_0": 1, "TEXCOORD_0": 2},
                                "indices": 3}]}],
    "buffers": [{"byteLength": 140, "uri": "data:application/octet-stream;base64,)" +
                           base64(buffer) + R"("}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48},
                    {"buffer": 0, "byteOffset": 48, "byteLength": 48},
                    {"buffer": 0, "byteOffset": 96, "byteLength": 32},
                    {"buffer": 0, "byteOffset": 128, "byteLength": 12}],
    "accessors": [
      {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
       "min": [0, 0, 0], "max": [1, 1, 0]},
      {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
      {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
      {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}]
  })";
  write_text(dir / "quad.gltf", gltf);
  const TriangleMesh mesh = import_mesh(dir / "quad.gltf");
  ASSERT_EQ(mesh.vertices_mm.size(), 4u);
  ASSERT_EQ(mesh.faces.size(), 2u);
  ASSERT_TRUE(mesh.has_colors());
  ASSERT_TRUE(mesh.has_uvs());
  for (size_t i = 0; i < 4; ++i) {
    // Find the file's vertex this one came from: the node translation is applied.
    int source = -1;
    for (int s = 0; s < 4; ++s) {
      if (mesh.vertices_mm[i] ==
          Eigen::Vector3f(positions[s][0] + 10, positions[s][1] + 20, positions[s][2] + 30)) {
        source = s;
      }
    }
    ASSERT_GE(source, 0) << "vertex " << i << " = " << mesh.vertices_mm[i].transpose();
    EXPECT_EQ(mesh.colors[i],
              Eigen::Vector3f(colors[source][0], colors[source][1], colors[source][2]));
    // assimp turns glTF's top-left UV origin into the bottom-left one of OBJ/PLY: v' = 1 - v.
    EXPECT_FLOAT_EQ(mesh.uvs[i].x(), uvs[source][0]);
    EXPECT_FLOAT_EQ(mesh.uvs[i].y(), 1.0f - uvs[source][1]);
  }
}

TEST(MeshImport, WritePlyRoundTripIsBitExact) {
  const fs::path dir = test::fresh_temp_dir();
  cv::imwrite((dir / "tex.png").string(), cv::Mat(2, 2, CV_8UC3, cv::Scalar(1, 2, 3)));
  TriangleMesh mesh;
  const int n = 50;
  for (int i = 0; i < n; ++i) {
    const float a = 0.37f * static_cast<float>(i);
    mesh.vertices_mm.emplace_back(std::cos(a) * 12.345678f, std::sin(a) / 3.0f, 1e-7f * i - 0.1f);
    mesh.normals.push_back(Eigen::Vector3f(std::cos(a), std::sin(a), 0.3f).normalized());
    mesh.colors.emplace_back(static_cast<float>(i) / 255.0f, static_cast<float>(2 * i) / 255.0f,
                             static_cast<float>(255 - i) / 255.0f);
    mesh.uvs.emplace_back(static_cast<float>(i) / 7.0f, 1.0f - static_cast<float>(i) / 11.0f);
  }
  for (uint32_t i = 0; i + 2 < n; ++i) mesh.faces.push_back({i, i + 1, i + 2});
  mesh.texture = fs::absolute(dir / "tex.png");
  write_ply(dir / "out.ply", mesh);
  const TriangleMesh back = import_mesh(dir / "out.ply");
  ASSERT_EQ(back.vertices_mm.size(), mesh.vertices_mm.size());
  EXPECT_EQ(std::memcmp(back.vertices_mm.data(), mesh.vertices_mm.data(),
                        sizeof(float) * 3 * mesh.vertices_mm.size()),
            0);
  ASSERT_EQ(back.normals.size(), mesh.normals.size());
  EXPECT_EQ(std::memcmp(back.normals.data(), mesh.normals.data(), sizeof(float) * 3 * n), 0);
  ASSERT_EQ(back.uvs.size(), mesh.uvs.size());
  EXPECT_EQ(std::memcmp(back.uvs.data(), mesh.uvs.data(), sizeof(float) * 2 * n), 0);
  EXPECT_EQ(back.colors, mesh.colors);  // k / 255 survives the 8-bit file exactly
  EXPECT_EQ(back.faces, mesh.faces);
  EXPECT_EQ(back.texture, mesh.texture.lexically_normal());
  // No temporary file is left beside it.
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_NE(entry.path().filename().string().rfind(".tmp-", 0), 0u) << entry.path();
  }
}

TEST(MeshImport, WritePlyWithoutOptionalAttributes) {
  const fs::path dir = test::fresh_temp_dir();
  TriangleMesh mesh;
  mesh.vertices_mm = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.faces = {{0, 1, 2}};
  write_ply(dir / "bare.ply", mesh);
  const TriangleMesh back = import_mesh(dir / "bare.ply");
  EXPECT_EQ(back.vertices_mm, mesh.vertices_mm);
  EXPECT_FALSE(back.has_colors());
  EXPECT_FALSE(back.has_uvs());
  ASSERT_TRUE(back.has_normals());  // computed on import
  EXPECT_EQ(back.normals[0], Eigen::Vector3f(0, 0, 1));
}

TEST(MeshImportErrors, MissingFile) {
  const fs::path file = test::fresh_temp_dir() / "nothing_here.ply";
  expect_error([&] { import_mesh(file); }, {file.string(), "expected", "no such file"});
}

TEST(MeshImportErrors, TruncatedBinaryPly) {
  const fs::path dir = test::fresh_temp_dir();
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\nproperty list uchar int "
      "vertex_indices\nend_header\n";
  for (int i = 0; i < 5; ++i) append(ply, 1.0f);  // 5 of the 9 floats
  write_text(dir / "truncated.ply", ply);
  // The header's counts do not fit the bytes: refused before any vertex is read.
  expect_error([&] { import_mesh(dir / "truncated.ply"); },
               {"truncated.ply", "element 'vertex'", "fits the file's 20 data bytes", "found 3"});
}

TEST(MeshImportErrors, HugeCountsInTheHeaderAreRefusedBeforeAllocating) {
  const fs::path dir = test::fresh_temp_dir();
  for (const char* format : {"binary_little_endian", "ascii"}) {
    std::string ply = std::string("ply\nformat ") + format +
                      " 1.0\nelement vertex 1000000000000\nproperty float x\nproperty float y\n"
                      "property float z\nelement face 1000000000000\nproperty list uchar int "
                      "vertex_indices\nend_header\n";
    for (int i = 0; i < 9; ++i) append(ply, 1.0f);
    write_text(dir / "huge.ply", ply);
    expect_error([&] { import_mesh(dir / "huge.ply"); },
                 {"huge.ply", "element 'vertex'", "fits the file", "found 1000000000000"});
  }
}

/// A binary glTF (GLB) of one triangle: the JSON chunk, then the BIN chunk of its positions and
/// indices. Byte offsets: total length at 8, the JSON chunk's length at 12, the BIN chunk's
/// length at `bin_length_at`.
std::string triangle_glb(size_t& bin_length_at) {
  std::string bin;
  for (float x : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) append(bin, x);
  for (uint16_t index : {0, 1, 2}) append(bin, index);
  bin.resize(44, '\0');  // 4-byte aligned
  std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0},
    "indices": 1}]}], "buffers": [{"byteLength": 44}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                    {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                   "min": [0, 0, 0], "max": [1, 1, 0]},
                  {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]})";
  json.resize((json.size() + 3) / 4 * 4, ' ');
  std::string glb = "glTF";
  append(glb, uint32_t{2});
  append(glb, static_cast<uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  append(glb, static_cast<uint32_t>(json.size()));
  append(glb, uint32_t{0x4E4F534A});  // "JSON"
  glb += json;
  bin_length_at = glb.size();
  append(glb, static_cast<uint32_t>(bin.size()));
  append(glb, uint32_t{0x004E4942});  // "BIN"
  return glb + bin;
}

// assimp 5.2 allocates a GLB's JSON chunk at the length the header claims before it finds the
// file short (the fuzzer's 771-byte file cost 2 GB): such lengths are refused before assimp reads
// the file, naming the field; the intact file imports.
TEST(MeshImportErrors, GlbLengthsBeyondTheFileAreRefusedBeforeAllocating) {
  const fs::path dir = test::fresh_temp_dir();
  size_t bin_length_at = 0;
  const std::string glb = triangle_glb(bin_length_at);
  write_text(dir / "tri.glb", glb);
  const TriangleMesh mesh = import_mesh(dir / "tri.glb");
  EXPECT_EQ(mesh.vertices_mm.size(), 3u);
  EXPECT_EQ(mesh.faces.size(), 1u);
  const auto edited = [&](size_t at, uint32_t value) {
    std::string bytes = glb;
    std::memcpy(&bytes[at], &value, 4);
    write_text(dir / "tri.glb", bytes);
    return dir / "tri.glb";
  };
  const std::string size = std::to_string(glb.size());
  expect_error([&] { import_mesh(edited(12, 0x80000002u)); },
               {"tri.glb: GLB chunk 0 length: expected at most " + std::to_string(glb.size() - 20) +
                    " bytes (what the file holds from byte 20)",
                "found 2147483650 bytes"});
  expect_error([&] { import_mesh(edited(bin_length_at, 1000000000u)); },
               {"tri.glb: GLB chunk 1 length", "found 1000000000 bytes"});
  expect_error([&] { import_mesh(edited(8, 1000000000u)); },
               {"tri.glb: GLB header length: expected at most " + size, "found 1000000000"});
}

TEST(MeshImportErrors, TruncatedAsciiPly) {
  const fs::path dir = test::fresh_temp_dir();
  std::string ply = kAsciiPly;
  ply.resize(ply.find("4 0 1 2 3"));
  write_text(dir / "short.ply", ply);
  expect_error([&] { import_mesh(dir / "short.ply"); },
               {"short.ply", "face data", "expected a number", "end of file"});
}

TEST(MeshImportErrors, GarbagePlyHeader) {
  const fs::path dir = test::fresh_temp_dir();
  write_text(dir / "garbage.ply", "plyx\x01\x02 not a header at all");
  expect_error([&] { import_mesh(dir / "garbage.ply"); },
               {"garbage.ply", "PLY header", "expected 'ply' on the first line"});
  write_text(dir / "noend.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n");
  expect_error([&] { import_mesh(dir / "noend.ply"); }, {"noend.ply", "end_header"});
  write_text(dir / "badformat.ply", "ply\nformat zip 1.0\nend_header\n");
  expect_error([&] { import_mesh(dir / "badformat.ply"); },
               {"badformat.ply", "ascii, binary_little_endian or binary_big_endian", "zip"});
  write_text(dir / "badtype.ply",
             "ply\nformat ascii 1.0\nelement vertex 1\nproperty quaternion x\nend_header\n");
  expect_error([&] { import_mesh(dir / "badtype.ply"); }, {"badtype.ply", "line 4", "quaternion"});
}

TEST(MeshImportErrors, MeshWithoutFaces) {
  const fs::path dir = test::fresh_temp_dir();
  write_text(dir / "points.ply",
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
             "property float z\nelement face 0\nproperty list uchar int vertex_indices\n"
             "end_header\n0 0 0\n1 0 0\n0 1 0\n");
  expect_error([&] { import_mesh(dir / "points.ply"); },
               {"points.ply", "faces", "expected at least one face", "none"});
}

TEST(MeshImportErrors, NanVertex) {
  const fs::path dir = test::fresh_temp_dir();
  write_text(dir / "nan.ply",
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
             "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
             "end_header\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
  expect_error([&] { import_mesh(dir / "nan.ply"); },
               {"nan.ply", "vertex 1", "expected finite coordinates", "nan"});
}

TEST(MeshImportErrors, FaceIndexOutOfRange) {
  const fs::path dir = test::fresh_temp_dir();
  write_text(dir / "index.ply",
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
             "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
             "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
  expect_error([&] { import_mesh(dir / "index.ply"); },
               {"index.ply", "face 0", "expected vertex indices in 0..2", "found 3"});
}

TEST(MeshImportErrors, UnreadableObjAndGltf) {
  const fs::path dir = test::fresh_temp_dir();
  write_text(dir / "broken.gltf", "{ this is not json");
  expect_error([&] { import_mesh(dir / "broken.gltf"); }, {"broken.gltf", "expected"});
  write_text(dir / "lines.obj", "v 0 0 0\nv 1 0 0\nl 1 2\n");
  expect_error([&] { import_mesh(dir / "lines.obj"); }, {"lines.obj", "expected"});
}

TEST(MeshImportErrors, MissingTexture) {
  const fs::path dir = test::fresh_temp_dir();
  std::string ply = kAsciiPly;
  ply.insert(ply.find("element vertex"), "comment TextureFile gone.png\n");
  write_text(dir / "lost.ply", ply);
  expect_error([&] { import_mesh(dir / "lost.ply"); },
               {"lost.ply", "TextureFile", "expected an existing texture image", "gone.png"});
}

}  // namespace
}  // namespace rdpn
