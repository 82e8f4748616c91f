// libFuzzer target: the symmetries file of `rdpn-render models --symmetries FILE`
// (plan_model_build, render/models/model_builder.h, which validates it), then the build of the
// one input model with it (build_object_db applies the symmetries). The input model is a small
// valid tetrahedron, obj_000001.ply. Expected: a plan and a database, or rdpn::Error.
#include "render/models/model_builder.h"
#include "tests/fuzz/fuzz_common.h"

namespace {

// A tetrahedron, mm.
constexpr char kTetrahedron[] =
    "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
    "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n"
    "0 0 0\n10 0 0\n0 10 0\n0 0 10\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const auto model = rdpn::fuzz::write_text("obj_000001.ply", kTetrahedron);
  rdpn::ModelBuildOptions options;
  options.inputs = {model.string()};
  options.anchors = 4;
  options.symmetries = rdpn::fuzz::write_input("symmetries.json", data, size).string();
  rdpn::fuzz::expect_ok_or_error([&] {
    const rdpn::ModelBuildPlan plan = rdpn::plan_model_build(options);
    rdpn::build_object_db(plan, options);
  });
  return 0;
}
