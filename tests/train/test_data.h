#pragma once
// A tiny BOP split rendered once from assets/ with the rdpn-render binary (1 scene, 3 views),
// shared by the tests of one build, and tiny training configurations over it.
#include <filesystem>
#include <string>

#include "train/training/config.h"

namespace rdpn::train::test {

/// DATASET folder with models/ and train_synt/ (made on first use; safe under ctest -j).
std::filesystem::path tiny_dataset();
/// A fresh empty folder for this test.
std::filesystem::path fresh_dir();
/// The tiny preset on tiny_dataset(), batch 4, no augmentation, one thread, run folder `out`.
TrainConfig tiny_config(const std::filesystem::path& out);

}  // namespace rdpn::train::test
