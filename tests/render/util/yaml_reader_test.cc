// The validating YAML reader shared by recipes and training configurations: repeated keys,
// unknown keys with "did you mean", line numbers, limits.
#include "render/util/yaml_reader.h"

#include <gtest/gtest.h>

#include "render/scene/recipe_reader.h"
#include "tests/render/error_of.h"

namespace rdpn {
namespace {

using test::error_of;

const yaml::Context kFile{"my.yaml", {}};

TEST(YamlReader, RepeatedKeyIsAnErrorNamingBothLines) {
  const std::string message =
      error_of([] { yaml::parse(kFile, "a: 1\nb:\n  c: 2\n  d: 3\n  c: 4\n"); });
  EXPECT_NE(message.find("my.yaml: b.c (line 5)"), std::string::npos) << message;
  EXPECT_NE(message.find("first on line 3"), std::string::npos) << message;
}

TEST(YamlReader, RepeatedKeyInsideAListItemIsFound) {
  const std::string message = error_of([] { yaml::parse(kFile, "l:\n  - {x: 1, x: 2}\n"); });
  EXPECT_NE(message.find("l[0].x"), std::string::npos) << message;
}

TEST(YamlReader, UnknownKeyNamesTheClosestWithItsLine) {
  yaml::Section section(kFile, yaml::parse(kFile, "steps: 3\nbatch_sise: 4\n"), "train");
  int64_t steps = 0;
  int batch = 0;
  section.get("steps", steps, 0, 10);
  section.get("batch_size", batch, 1, 10);
  const std::string message = error_of([&] { section.finish(); });
  EXPECT_NE(message.find("train.batch_sise (line 2)"), std::string::npos) << message;
  EXPECT_NE(message.find("did you mean 'batch_size'"), std::string::npos) << message;
}

TEST(YamlReader, ValuesOutsideTheirLimitsNameLimitAndLine) {
  yaml::Section section(kFile, yaml::parse(kFile, "lr: -1\nthreads: 0\nname: adam\n"), "optim");
  double lr = 1;
  const std::string lr_message = error_of([&] { section.get("lr", lr, 0, 1); });
  EXPECT_NE(lr_message.find("optim.lr (line 1): expected a number in [0, 1], found '-1'"),
            std::string::npos)
      << lr_message;
  int threads = 1;
  const std::string threads_message = error_of([&] { section.get("threads", threads, 1); });
  EXPECT_NE(threads_message.find("an integer >= 1"), std::string::npos) << threads_message;
  std::string name;
  const std::string choice_message = error_of([&] {
    section.get_choice("name", name, {"ranger", "adamw"});
  });
  EXPECT_NE(choice_message.find("one of ranger, adamw"), std::string::npos) << choice_message;
  EXPECT_DOUBLE_EQ(lr, 1) << "a rejected value must leave the default";
}

TEST(YamlReader, AbsentKeysLeaveDefaultsAndAMissingSectionIsEmpty) {
  yaml::Section section(kFile, YAML::Node(YAML::NodeType::Undefined), "zoom");
  double pad = 1.5;
  std::vector<int> ids{3};
  section.get("pad_scale", pad);
  section.get("ids", ids);
  section.finish();
  EXPECT_DOUBLE_EQ(pad, 1.5);
  EXPECT_EQ(ids, std::vector<int>{3});
}

TEST(YamlReader, RecipesRejectRepeatedKeys) {
  const std::string message =
      error_of([] { parse_recipe("targets: {models: m}\nviews: 2\nviews: 3\n", "scenes/x.yaml"); });
  EXPECT_NE(message.find("scenes/x.yaml: views (line 3)"), std::string::npos) << message;
}

}  // namespace
}  // namespace rdpn
