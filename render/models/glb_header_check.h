#pragma once
// A check of a binary glTF (GLB) file's header against the file's length, before assimp reads
// it: assimp 5.2 allocates the JSON chunk at the length the header claims (up to 4 GB) before it
// finds the file too short, so a 771-byte hostile file cost 2 GB (tests/fuzz/README.md).
#include <filesystem>

namespace rdpn {

/// For a file that starts with the GLB magic "glTF": throws rdpn::Error naming `file` and the
/// field when the header's total length is more than the file holds, or a chunk's length (glTF
/// 2: the first chunk's and every later one within the total length; glTF 1: the scene's) is more
/// than the file holds after that chunk's header.
/// Any other file (not GLB, too short for a header, another version) is left to assimp.
void check_glb_header(const std::filesystem::path& file);

}  // namespace rdpn
