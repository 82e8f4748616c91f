// libFuzzer target: the PLY reader, through import_mesh (render/models/mesh_files.h) as
// `rdpn-render models` and ObjectDb::load call it. Expected: a mesh or rdpn::Error.
#include "render/models/mesh_files.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto file = rdpn::fuzz::write_input("input.ply", data, size);
  rdpn::fuzz::expect_ok_or_error([&] { rdpn::import_mesh(file, rdpn::LengthUnit::kMetre); });
  return 0;
}
