// libFuzzer target: the anchors.json reader (read_anchors_json, render/models/object_db.h).
// Expected: the anchors or rdpn::Error.
#include "render/models/object_db.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto file = rdpn::fuzz::write_input("anchors.json", data, size);
  rdpn::fuzz::expect_ok_or_error([&] { rdpn::read_anchors_json(file); });
  return 0;
}
