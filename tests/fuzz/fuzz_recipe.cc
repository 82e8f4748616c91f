// libFuzzer target: the scene recipe reader (load_recipe, render/scene/recipe_reader.h), as
// `rdpn-render scenes --recipe FILE` calls it. Expected: a recipe or rdpn::Error.
#include "render/scene/recipe_reader.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto file = rdpn::fuzz::write_input("recipe.yaml", data, size);
  rdpn::fuzz::expect_ok_or_error([&] { rdpn::load_recipe(file); });
  return 0;
}
