#include "render/util/json_io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "render/util/atomic_file.h"
#include "render/util/error.h"
#include "tests/render/error_of.h"
#include "tests/render/test_paths.h"

namespace rdpn {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using test::write_text;

TEST(JsonIoRead, MalformedJsonNamesTheFile) {
  const fs::path file = test::fresh_temp_dir() / "broken.json";
  write_text(file, "{\"3\": [1, 2,\n");
  const std::string message = test::error_of([&] { read_json(file); });
  EXPECT_NE(message.find(file.string()), std::string::npos) << message;
  EXPECT_NE(message.find("expected valid JSON"), std::string::npos) << message;
}

TEST(JsonIoRead, ANumberBeyondDoubleIsABadInputNamingTheFile) {
  const fs::path dir = test::fresh_temp_dir();
  write_text(dir / "scene_gt.json", R"({"0": [{"cam_t_m2c": [1e400, 0, 0]}]})");
  try {
    read_json(dir / "scene_gt.json");
    ADD_FAILURE() << "no error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("scene_gt.json"), std::string::npos) << error.what();
  }
}

TEST(JsonIoRead, MissingFileNamesTheFile) {
  const fs::path file = test::fresh_temp_dir() / "absent.json";
  const std::string message = test::error_of([&] { read_json(file); });
  EXPECT_NE(message.find(file.string()), std::string::npos) << message;
  EXPECT_NE(message.find("no such file"), std::string::npos) << message;
}

TEST(JsonIoFormat, BopLayoutWithNumericKeyOrder) {
  json value = json::object();
  value["10"] = json::array({json{{"obj_id", 2}}, json{{"obj_id", 3}}});
  value["2"] = json{{"cam_K", {1.5, 0.0, 2}}, {"depth_scale", 0.1}};
  value["1"] = json::array({1, 2, 3});
  const std::string expected =
      "{\n"
      "  \"1\": [1,2,3],\n"
      "  \"2\": {\"cam_K\":[1.5,0.0,2],\"depth_scale\":0.1},\n"
      "  \"10\": [\n"
      "    {\"obj_id\":2},\n"
      "    {\"obj_id\":3}\n"
      "  ]\n"
      "}\n";
  EXPECT_EQ(format_json_bop_style(value), expected);
}

TEST(JsonIoFormat, NonNumericKeysStayAlphabetical) {
  const json value = {{"width", 640}, {"cx", 1.25}, {"depth_scale", 1.0}};
  EXPECT_EQ(format_json_bop_style(value),
            "{\n  \"cx\": 1.25,\n  \"depth_scale\": 1.0,\n  \"width\": 640\n}\n");
  EXPECT_EQ(format_json_bop_style(json::object()), "{}\n");
}

TEST(JsonIoFormat, WriteReadRoundTripIsExact) {
  const fs::path file = test::fresh_temp_dir() / "values.json";
  json value = json::object();
  value["7"] = json::array({json{{"t", {0.1, 1112.83112737, -113.74032768, 1e-300}}}});
  value["12"] = json::array();
  write_json(file, value);
  EXPECT_EQ(read_json(file), value);
  EXPECT_EQ(read_file(file), format_json_bop_style(value));
  EXPECT_FALSE(fs::exists(temporary_path_for(file)));
}

TEST(JsonIoFields, ReadNumberArrayErrors) {
  double out[9];
  const std::string short_message = test::error_of([&] {
    read_number_array(json::array({1, 2, 3, 4, 5, 6, 7, 8}), 9, out, "f.json: cam_R_m2c");
  });
  EXPECT_EQ(short_message, "f.json: cam_R_m2c: expected an array of 9 numbers, found 8 elements");
  const std::string type_message =
      test::error_of([&] { read_number_array(json("text"), 3, out, "f.json: cam_t_m2c"); });
  EXPECT_EQ(type_message, "f.json: cam_t_m2c: expected an array of 3 numbers, found string");
  const std::string element_message = test::error_of([&] {
    read_number_array(json::array({1, "x", 3}), 3, out, "f.json: t");
  });
  EXPECT_NE(element_message.find("f.json: t[1]"), std::string::npos) << element_message;
  EXPECT_NE(element_message.find("expected a number"), std::string::npos) << element_message;

  read_number_array(json::array({1, 2.5, -3}), 3, out, "f.json: t");
  EXPECT_EQ(out[0], 1.0);
  EXPECT_EQ(out[1], 2.5);
  EXPECT_EQ(out[2], -3.0);
}

TEST(JsonIoFields, RequireReadIntAndKeys) {
  const json object = {{"obj_id", 1.5}};
  EXPECT_EQ(test::error_of([&] { require(object, "cam_K", "f.json", "an array of 9 numbers"); }),
            "f.json: cam_K: expected an array of 9 numbers, found missing");
  EXPECT_NE(test::error_of([&] {
              read_int(object["obj_id"], "f.json: obj_id");
            }).find("f.json: obj_id: expected an integer, found 1.5"),
            std::string::npos);
  EXPECT_EQ(read_int(json(7), "x"), 7);
  EXPECT_EQ(read_number(json(7), "x"), 7.0);
  EXPECT_EQ(parse_int_key("12", "f.json"), 12);
  EXPECT_NE(test::error_of([&] { parse_int_key("12a", "f.json"); }).find("f.json"),
            std::string::npos);
  EXPECT_THROW(parse_int_key("", "f.json"), Error);
  EXPECT_THROW(parse_int_key("-1", "f.json"), Error);
}

}  // namespace
}  // namespace rdpn
