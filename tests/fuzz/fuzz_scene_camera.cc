// libFuzzer target: the scene_camera.json reader (read_scene_camera, render/io/bop_io.h), with
// the image size of a 640 x 480 camera.json. Expected: the cameras or rdpn::Error.
#include "render/io/bop_io.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto file = rdpn::fuzz::write_input("scene_camera.json", data, size);
  rdpn::fuzz::expect_ok_or_error([&] { rdpn::read_scene_camera(file, 640, 480); });
  return 0;
}
