// Same inputs and seed give byte-identical datasets, with 1 or 2 threads, and after a resumed
// run; different seeds give different data.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "render/models/object_db.h"
#include "tests/render/test_meshes.h"
#include "tests/render/test_paths.h"

namespace rdpn {
namespace {
namespace fs = std::filesystem;

using test::read_tree;

int run(const std::string& command) {
  return std::system((command + " > /dev/null 2>&1").c_str());
}

class Determinism : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::fresh_temp_dir();
    ObjectDb db;
    db.add(test::make_model(1, test::make_box(70, 50, 30), 16));
    db.add(test::make_model(2, test::make_uv_sphere(35, 64, 32), 16));
    db.add(test::make_model(3, test::make_box(110, 30, 30), 16));
    db.save(dir_ / "models");
  }
  std::string scenes_command(const fs::path& out, int threads, int seed, int count = 3) const {
    return test::render_binary().string() + " scenes --models " + (dir_ / "models").string() +
           " --out " + out.string() + " --scenes " + std::to_string(count) + " --views 2" +
           " --objects 2:3 --seed " + std::to_string(seed) + " --threads " +
           std::to_string(threads);
  }
  fs::path dir_;
};

TEST_F(Determinism, ByteIdenticalWithOneOrTwoThreads) {
  ASSERT_EQ(run(scenes_command(dir_ / "one", 1, 5)), 0);
  ASSERT_EQ(run(scenes_command(dir_ / "two", 2, 5)), 0);
  const auto one = read_tree(dir_ / "one"), two = read_tree(dir_ / "two");
  ASSERT_GT(one.size(), 30u);
  EXPECT_EQ(one.size(), two.size());
  for (const auto& [path, bytes] : one) {
    ASSERT_TRUE(two.count(path)) << path;
    EXPECT_TRUE(bytes == two.at(path)) << path << " differs between 1 and 2 threads";
  }
}

TEST_F(Determinism, ResumedRunEqualsUninterruptedOne) {
  const fs::path out = dir_ / "resumed";
  ASSERT_EQ(run(scenes_command(out, 2, 9)), 0);
  const auto complete = read_tree(out);
  // An interrupted run leaves a missing scene and a stale temporary folder behind.
  fs::remove_all(out / "train_synt" / "000001");
  fs::create_directories(out / "train_synt" / ".tmp-000001" / "rgb");
  std::ofstream(out / "train_synt" / ".tmp-000001" / "rgb" / "000000.png") << "partial";
  ASSERT_EQ(run(scenes_command(out, 2, 9)), 0);
  const auto resumed = read_tree(out);
  EXPECT_EQ(resumed.size(), complete.size());
  for (const auto& [path, bytes] : complete) {
    ASSERT_TRUE(resumed.count(path)) << path;
    EXPECT_TRUE(bytes == resumed.at(path)) << path;
  }
  EXPECT_FALSE(fs::exists(out / "train_synt" / ".tmp-000001"));
}

TEST_F(Determinism, OtherSeedGivesOtherScenes) {
  ASSERT_EQ(run(scenes_command(dir_ / "a", 2, 1, 1)), 0);
  ASSERT_EQ(run(scenes_command(dir_ / "b", 2, 2, 1)), 0);
  const auto a = read_tree(dir_ / "a"), b = read_tree(dir_ / "b");
  const std::string key = "train_synt/000000/scene_gt.json";
  ASSERT_TRUE(a.count(key) && b.count(key));
  EXPECT_NE(a.at(key), b.at(key));
}

}  // namespace
}  // namespace rdpn
