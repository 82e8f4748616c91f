// libFuzzer target: the dataset camera.json reader (read_camera_json, render/io/bop_io.h).
// Expected: a camera or rdpn::Error.
#include "render/io/bop_io.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto file = rdpn::fuzz::write_input("camera.json", data, size);
  rdpn::fuzz::expect_ok_or_error([&] { rdpn::read_camera_json(file); });
  return 0;
}
