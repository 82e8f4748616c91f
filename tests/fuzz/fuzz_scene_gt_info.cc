// libFuzzer target: the scene_gt_info.json reader (read_scene_gt_info, render/io/bop_io.h).
// Expected: the entries or rdpn::Error.
#include "render/io/bop_io.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto file = rdpn::fuzz::write_input("scene_gt_info.json", data, size);
  rdpn::fuzz::expect_ok_or_error([&] { rdpn::read_scene_gt_info(file); });
  return 0;
}
