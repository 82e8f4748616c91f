// libFuzzer target: the assimp path of import_mesh (render/models/mesh_files.h), for the
// extensions `rdpn-render models` takes besides PLY. The first input byte picks the extension
// (.obj, .stl, .gltf, .glb), the rest is the file. Expected: a mesh or rdpn::Error.
#include <string>

#include "render/models/mesh_files.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const char* const kExtensions[] = {".obj", ".stl", ".gltf", ".glb"};
  const std::string name = std::string("input") + kExtensions[data[0] % 4];
  const auto file = rdpn::fuzz::write_input(name, data + 1, size - 1);
  rdpn::fuzz::expect_ok_or_error([&] { rdpn::import_mesh(file); });
  return 0;
}
