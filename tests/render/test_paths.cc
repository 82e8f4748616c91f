#include "tests/render/test_paths.h"

#include <unistd.h>

#include <fstream>
#include <sstream>

namespace rdpn::test {
namespace fs = std::filesystem;

fs::path lmo_dir() {
  return fs::path(RDPN_SHARED_DIR) / "data" / "lmo";
}

bool have_lmo() {
  return fs::exists(lmo_dir() / "models" / "models_info.json");
}

fs::path source_dir() {
  return fs::path(RDPN_SOURCE_DIR);
}

fs::path render_binary() {
  return fs::path(RDPN_RENDER_BINARY);
}

fs::path fresh_temp_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = "rdpn-test-" + std::to_string(::getpid());
  if (info) name += std::string("-") + info->test_suite_name() + "-" + info->name();
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  const fs::path dir = fs::temp_directory_path() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::map<std::string, std::string> read_tree(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (!entry.is_regular_file()) continue;
    std::ifstream in(entry.path(), std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    files[fs::relative(entry.path(), root).string()] = bytes.str();
  }
  return files;
}

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
}

}  // namespace rdpn::test
