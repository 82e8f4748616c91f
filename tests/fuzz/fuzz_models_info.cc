// libFuzzer target: models_info.json through ObjectDb::load (render/models/object_db.h), the
// reader of every BOP models folder (`rdpn-render scenes`, `labels`, `verify`, the trainer). The
// folder holds the input as models_info.json and one small valid model, obj_000001.ply, and no
// anchors.json (anchors are computed, K = 4). Expected: the database or rdpn::Error.
#include "render/models/object_db.h"
#include "tests/fuzz/fuzz_common.h"

namespace {

// A tetrahedron, mm.
constexpr char kTetrahedron[] =
    "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
    "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n"
    "0 0 0\n10 0 0\n0 10 0\n0 0 10\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const auto models = [] {
    const auto dir = rdpn::fuzz::scratch_dir() / "models";
    std::filesystem::create_directories(dir);
    rdpn::fuzz::write_text("models/obj_000001.ply", kTetrahedron);
    return dir;
  }();
  rdpn::fuzz::write_input("models/models_info.json", data, size);
  rdpn::fuzz::expect_ok_or_error([&] { rdpn::ObjectDb::load(models, 4); });
  return 0;
}
