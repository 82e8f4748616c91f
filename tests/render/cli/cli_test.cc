// rdpn-render end to end: bad input gives a clear message naming the file and a non-zero exit,
// and leaves nothing that looks complete.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "render/models/object_db.h"
#include "tests/render/test_meshes.h"
#include "tests/render/test_paths.h"
#include "tests/render/test_shell.h"

namespace rdpn {
namespace {
namespace fs = std::filesystem;

using Outcome = test::ShellOutcome;

Outcome run(const std::string& arguments) {
  return test::run_shell(test::render_binary().string() + " " + arguments);
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::fresh_temp_dir();
    ObjectDb db;
    db.add(test::make_model(1, test::make_box(60, 40, 30), 8));
    db.add(test::make_model(2, test::make_box(30, 30, 90), 8));
    db.save(dir_ / "models");
  }
  fs::path dir_;
};

TEST_F(Cli, ScenesRendersACompleteSplit) {
  const Outcome outcome = run("scenes --models " + (dir_ / "models").string() + " --out " +
                              (dir_ / "data").string() + " --scenes 1 --views 2 --objects 2");
  ASSERT_EQ(outcome.exit_code, 0) << outcome.output;
  const fs::path scene = dir_ / "data" / "train_synt" / "000000";
  for (const char* file : {"scene_gt.json", "scene_camera.json", "scene_gt_info.json",
                           "rgb/000001.png", "depth/000001.png", "mask/000001_000001.png",
                           "mask_visib/000000_000000.png", "labels/000000.exr"}) {
    EXPECT_TRUE(fs::exists(scene / file)) << file;
  }
  EXPECT_TRUE(fs::exists(dir_ / "data" / "camera.json"));
  for (const auto& entry : fs::recursive_directory_iterator(dir_ / "data")) {
    EXPECT_EQ(entry.path().filename().string().rfind(".tmp-", 0), std::string::npos)
        << "temporary left behind: " << entry.path();
  }
}

// A split is one folder of the output: "../x" or an absolute path would write outside --out.
TEST_F(Cli, SplitNamesThatLeaveTheOutputFolderAreRefused) {
  const fs::path out = dir_ / "data" / "inner";
  for (const std::string& split : {std::string("../escaped"), (dir_ / "absolute").string()}) {
    const Outcome scenes = run("scenes --models " + (dir_ / "models").string() + " --out " +
                               out.string() + " --split " + split + " --scenes 1 --views 1");
    EXPECT_EQ(scenes.exit_code, 2) << scenes.output;
    EXPECT_NE(scenes.output.find("--split"), std::string::npos) << scenes.output;
    const Outcome labels = run("labels --dataset " + out.string() + " --split " + split +
                               " --models " + (dir_ / "models").string());
    EXPECT_EQ(labels.exit_code, 2) << labels.output;
    EXPECT_NE(labels.output.find("--split"), std::string::npos) << labels.output;
  }
  EXPECT_FALSE(fs::exists(dir_ / "data" / "escaped"));
  // A negative seed is no seed (it used to wrap around to 2^64 - 1).
  const Outcome seed = run("scenes --models " + (dir_ / "models").string() + " --out " +
                           out.string() + " --seed -1 --scenes 1 --views 1");
  EXPECT_EQ(seed.exit_code, 2) << seed.output;
  EXPECT_NE(seed.output.find("--seed"), std::string::npos) << seed.output;
  EXPECT_FALSE(fs::exists(dir_ / "absolute"));
}

TEST_F(Cli, MissingModelsFolderIsAClearError) {
  const fs::path missing = dir_ / "no-such-models";
  const Outcome outcome =
      run("scenes --models " + missing.string() + " --out " + (dir_ / "data").string());
  EXPECT_NE(outcome.exit_code, 0);
  EXPECT_NE(outcome.output.find("no-such-models"), std::string::npos) << outcome.output;
  EXPECT_FALSE(fs::exists(dir_ / "data" / "train_synt" / "000000"));
}

TEST_F(Cli, MalformedModelsInfoIsAClearError) {
  std::ofstream(dir_ / "models" / "models_info.json") << "{\"1\": {\"diameter\": 3,";
  const Outcome outcome =
      run("scenes --models " + (dir_ / "models").string() + " --out " + (dir_ / "data").string());
  EXPECT_NE(outcome.exit_code, 0);
  EXPECT_NE(outcome.output.find("models_info.json"), std::string::npos) << outcome.output;
  EXPECT_NE(outcome.output.find("expected"), std::string::npos) << outcome.output;
}

TEST_F(Cli, UnwritableOutputIsAClearError) {
  std::ofstream(dir_ / "a-file") << "not a folder";
  const Outcome outcome = run("scenes --models " + (dir_ / "models").string() + " --out " +
                              (dir_ / "a-file" / "data").string());
  EXPECT_NE(outcome.exit_code, 0);
  EXPECT_NE(outcome.output.find("a-file"), std::string::npos) << outcome.output;
}

TEST_F(Cli, UnknownObjectIdIsAClearError) {
  const Outcome outcome = run("scenes --models " + (dir_ / "models").string() + " --out " +
                              (dir_ / "data").string() + " --obj-ids 1 7");
  EXPECT_NE(outcome.exit_code, 0);
  EXPECT_NE(outcome.output.find("7"), std::string::npos) << outcome.output;
  EXPECT_FALSE(fs::exists(dir_ / "data" / "train_synt" / "000000"));
}

/// Every regular file under `root` whose name starts with ".tmp" (a write that was not finished).
std::vector<std::string> temporaries_under(const fs::path& root) {
  std::vector<std::string> found;
  if (!fs::exists(root)) return found;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.path().filename().string().rfind(".tmp", 0) == 0) found.push_back(entry.path());
  }
  return found;
}

TEST_F(Cli, AFullDiskIsAClearErrorAndLeavesNothingThatLooksComplete) {
  // A file size limit (SIGXFSZ ignored: writes fail with EFBIG, as on a full disk) that the models
  // fit in and a frame's files do not: 64 KiB.
  const fs::path out = dir_ / "data";
  const std::string command = "bash -c \"trap '' XFSZ; ulimit -f 64; exec " +
                              test::render_binary().string() + " scenes --models " +
                              (dir_ / "models").string() + " --out " + out.string() +
                              " --scenes 2 --views 2\" 2>&1";
  std::string output;
  FILE* pipe = ::popen(command.c_str(), "r");
  std::array<char, 4096> buffer;
  size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    output.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2) << output;
  // The message names the file that could not be written, under the output folder, and why.
  EXPECT_NE(output.find(out.string()), std::string::npos) << output;
  EXPECT_NE(output.find("File too large"), std::string::npos) << output;
  EXPECT_TRUE(fs::exists(out / "models" / "models_info.json")) << "the models fit the limit";
  // Nothing half-written is left: the scene that failed has no folder, and a scene folder that
  // exists (another scene may have fit the limit) holds every file of every frame.
  EXPECT_EQ(temporaries_under(out), std::vector<std::string>{});
  const size_t failed_at = output.find("/.tmp-");
  ASSERT_NE(failed_at, std::string::npos)
      << "the failing file is in a scene's temporary folder: " << output;
  const std::string failed_scene = output.substr(failed_at + 6, 6);
  EXPECT_FALSE(fs::exists(out / "train_synt" / failed_scene)) << failed_scene;
  for (const char* scene : {"000000", "000001"}) {
    const fs::path dir = out / "train_synt" / scene;
    if (!fs::exists(dir)) continue;
    EXPECT_TRUE(fs::exists(dir / "scene_gt_info.json")) << scene;
    for (const char* sub : {"rgb", "depth", "labels"}) {
      int files = 0;
      for (const auto& entry : fs::directory_iterator(dir / sub)) files += entry.is_regular_file();
      EXPECT_EQ(files, 2) << scene << "/" << sub << ": one per view";
    }
  }
  // With room again, the same command completes the split.
  const Outcome again = run("scenes --models " + (dir_ / "models").string() + " --out " +
                            out.string() + " --scenes 2 --views 2");
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_TRUE(fs::exists(out / "train_synt" / "000001" / "scene_gt_info.json"));
}

TEST_F(Cli, AModelWithoutSurfaceIsAClearError) {
  // Three triangles whose vertices lie on one line (zero area), and one whose vertices coincide.
  const std::string line =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n10 0 0\n20 0 0\n3 0 1 2\n";
  const std::string point =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "5 5 5\n5 5 5\n5 5 5\n3 0 1 2\n";
  for (const auto& [name, text] : {std::pair<std::string, std::string>{"line.ply", line},
                                   std::pair<std::string, std::string>{"point.ply", point}}) {
    const fs::path file = dir_ / name;
    test::write_text(file, text);
    const fs::path out = dir_ / ("out-" + name);
    const Outcome outcome =
        run("models --in " + file.string() + " --out " + out.string() + " --anchors 1");
    EXPECT_EQ(outcome.exit_code, 2) << outcome.output;
    for (const char* part : {name.c_str(), "non-zero area", "zero area"}) {
      EXPECT_NE(outcome.output.find(part), std::string::npos) << part << ": " << outcome.output;
    }
    EXPECT_FALSE(fs::exists(out / "models_info.json")) << "nothing written for " << name;
  }
}

}  // namespace
}  // namespace rdpn
