// check_glb_header (glb_header_check.h). GLB layout (Khronos glTF 2.0, "Binary glTF Layout"):
// magic "glTF", uint32 version, uint32 total length; then chunks, each uint32 length, uint32
// type, length bytes. glTF 1's binary extension: magic, version 1, length, uint32 scene length,
// uint32 scene format, then the scene.
#include "render/models/glb_header_check.h"

#include <cstdint>
#include <fstream>
#include <string>

#include "render/util/error.h"
#include "render/util/little_endian.h"

namespace rdpn {
namespace {

/// Throws when `claimed` bytes at `at` do not fit a file of `length` bytes.
void check_fits(const std::filesystem::path& file, const std::string& field, uint64_t at,
                uint64_t claimed, uint64_t length) {
  const uint64_t rest = length > at ? length - at : 0;
  if (claimed <= rest) return;
  throw_input_error(file.string(), field,
                    "at most " + std::to_string(rest) + " bytes (what the file holds from byte " +
                        std::to_string(at) + ")",
                    std::to_string(claimed) + " bytes");
}

}  // namespace

void check_glb_header(const std::filesystem::path& file) {
  std::error_code error;
  const uint64_t length = std::filesystem::file_size(file, error);
  if (error) return;
  std::ifstream in(file, std::ios::binary);
  char magic[4];
  uint32_t version = 0, total = 0;
  if (!in.read(magic, 4) || std::string(magic, 4) != "glTF") return;
  if (!read_little_endian(in, version) || !read_little_endian(in, total)) return;
  if (version != 1 && version != 2) return;
  check_fits(file, "GLB header length", 0, total, length);
  if (version == 1) {
    uint32_t scene = 0, format = 0;
    if (!read_little_endian(in, scene) || !read_little_endian(in, format)) return;
    check_fits(file, "GLB (glTF 1) scene length", 20, scene, length);
    return;
  }
  // glTF 2: the first chunk (assimp reads the JSON chunk whatever the total length says), then
  // every chunk within the total length the header gives (checked against the file above).
  for (uint64_t at = 12, index = 0; index == 0 || at + 8 <= total; ++index) {
    uint32_t chunk = 0, type = 0;
    if (!read_little_endian(in, chunk) || !read_little_endian(in, type)) return;
    const std::string field = "GLB chunk " + std::to_string(index) + " length";
    check_fits(file, field, at + 8, chunk, length);
    at += 8 + static_cast<uint64_t>(chunk);
    in.seekg(static_cast<std::streamoff>(at));
  }
}

}  // namespace rdpn
