// Atomic writes never go through a link planted under the temporary name.
#include "render/util/atomic_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include "tests/render/test_paths.h"

namespace rdpn {
namespace {
namespace fs = std::filesystem;

TEST(AtomicFile, ALinkPlantedUnderTheTemporaryNameIsNotFollowed) {
  const fs::path dir = test::fresh_temp_dir();
  const fs::path victim = dir / "victim.txt", target = dir / "out.json";
  test::write_text(victim, "keep me");
  fs::create_symlink(victim, temporary_path_for(target));
  write_file_atomic(target, "written");
  EXPECT_EQ(read_file(victim), "keep me");
  EXPECT_EQ(read_file(target), "written");
  EXPECT_FALSE(fs::is_symlink(target));
  EXPECT_FALSE(fs::exists(fs::symlink_status(temporary_path_for(target))));
  // The same through a writer that opens the temporary path itself (as image and EXR writers do).
  fs::create_symlink(victim, temporary_path_for(target));
  write_atomic_with(target, [](const fs::path& temporary) {
    EXPECT_FALSE(fs::is_symlink(temporary));
    test::write_text(temporary, "again");
  });
  EXPECT_EQ(read_file(victim), "keep me");
  EXPECT_EQ(read_file(target), "again");
}

TEST(AtomicFile, AStaleTemporaryOfTheSamePidIsReplaced) {
  const fs::path dir = test::fresh_temp_dir();
  const fs::path target = dir / "out.txt";
  test::write_text(temporary_path_for(target), "stale partial bytes, longer than the new ones");
  write_file_atomic(target, "new");
  EXPECT_EQ(read_file(target), "new");
}

}  // namespace
}  // namespace rdpn
