// libFuzzer target: the label file reader (read_label_exr, render/io/label_file.h) of either
// version, both overloads (the second as the verifier and the trainer call it, with the frame
// size), the second with anchors (a version-2 file's residuals derived) for instances 1 and 2.
// Expected: the labels or rdpn::Error.
#include "render/io/label_file.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto file = rdpn::fuzz::write_input("labels.exr", data, size);
  rdpn::fuzz::expect_ok_or_error([&] {
    const rdpn::LabelImage labels = rdpn::read_label_exr(file);
    if (!labels.has_size(labels.width, labels.height)) __builtin_trap();  // the contract
  });
  static const rdpn::AnchorSet anchors({{1, 2, 3}, {-4, 5, 6}});
  const rdpn::InstanceAnchors instance_anchors = [](uint32_t instance) {
    return instance <= 2 ? &anchors : nullptr;
  };
  rdpn::fuzz::expect_ok_or_error([&] {
    const rdpn::LabelImage labels = rdpn::read_label_exr(file, 4, 3, instance_anchors);
    if (!labels.has_size(4, 3) || !labels.has_residuals()) __builtin_trap();
  });
  return 0;
}
