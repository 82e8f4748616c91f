#pragma once
// Paths the tests use, and the skip rule for tests that need ../shared.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>

namespace rdpn::test {

/// ../shared/data/lmo beside the project (the real LM-O models and conformance frames).
std::filesystem::path lmo_dir();
/// True when lmo_dir() holds the models; tests that need it call RDPN_SKIP_WITHOUT_LMO().
bool have_lmo();
/// The project's source tree (assets/, scenes/).
std::filesystem::path source_dir();
/// The rdpn-render binary built with the tests.
std::filesystem::path render_binary();
/// A fresh empty folder under the system temp dir, named after the running test.
std::filesystem::path fresh_temp_dir();
/// Every regular file under `root`: path relative to `root` -> its bytes (for byte-identity
/// checks).
std::map<std::string, std::string> read_tree(const std::filesystem::path& root);
/// Writes `text` to `file` as it is (binary), replacing it.
void write_text(const std::filesystem::path& file, const std::string& text);

}  // namespace rdpn::test

#define RDPN_SKIP_WITHOUT_LMO()                                                   \
  if (!::rdpn::test::have_lmo()) {                                                \
    GTEST_SKIP() << "needs the LM-O models at " << ::rdpn::test::lmo_dir()        \
                 << " (../shared/data/lmo beside the project); not present here"; \
  }
