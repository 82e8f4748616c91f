// libFuzzer target: the label file reader (read_label_exr, render/io/label_file.h), both
// overloads (the second as the verifier and the trainer call it, with the frame size).
// Expected: the labels or rdpn::Error.
#include "render/io/label_file.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto file = rdpn::fuzz::write_input("labels.exr", data, size);
  rdpn::fuzz::expect_ok_or_error([&] {
    const rdpn::LabelImage labels = rdpn::read_label_exr(file);
    if (!labels.has_size(labels.width, labels.height)) __builtin_trap();  // the contract
  });
  rdpn::fuzz::expect_ok_or_error([&] { rdpn::read_label_exr(file, 4, 3); });
  return 0;
}
