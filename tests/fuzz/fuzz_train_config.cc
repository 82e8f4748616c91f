// libFuzzer target: the training configuration reader (load_config, train/training/config.h),
// as `rdpn-train fit --config FILE` calls it; a configuration it accepts must also survive
// config_to_yaml and parse_config of that (the saved resolved configuration of every run).
// Expected: a configuration or rdpn::Error.
#include "tests/fuzz/fuzz_common.h"
#include "train/training/config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto file = rdpn::fuzz::write_input("config.yaml", data, size);
  rdpn::train::TrainConfig config;
  bool read = false;
  rdpn::fuzz::expect_ok_or_error([&] {
    config = rdpn::train::load_config(file);
    read = true;
  });
  // The resolved configuration of an accepted file is read back without error.
  if (read) rdpn::train::parse_config(rdpn::train::config_to_yaml(config), "resolved");
  return 0;
}
