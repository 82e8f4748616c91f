#include "render/util/json_io.h"

#include <algorithm>
#include <cstdlib>
#include <vector>

#include "render/util/atomic_file.h"
#include "render/util/error.h"

namespace rdpn {
namespace fs = std::filesystem;
using nlohmann::json;

json read_json(const fs::path& file) {
  const std::string text = read_file(file);
  try {
    return json::parse(text);
  } catch (const json::exception& error) {  // syntax, and numbers out of range (1e400)
    throw_input_error(file.string(), "", "valid JSON", error.what());
  }
}

namespace {

bool all_keys_are_integers(const json& object) {
  for (const auto& item : object.items()) {
    const std::string& key = item.key();
    if (key.empty() || key.size() > 9) return false;
    if (!std::all_of(key.begin(), key.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      return false;
    }
  }
  return true;
}

std::vector<std::string> ordered_keys(const json& object) {
  std::vector<std::string> keys;
  for (const auto& item : object.items()) keys.push_back(item.key());
  if (all_keys_are_integers(object)) {
    std::stable_sort(keys.begin(), keys.end(), [](const std::string& a, const std::string& b) {
      return std::atol(a.c_str()) < std::atol(b.c_str());
    });
  }
  return keys;
}

void append_member_value(std::string& out, const json& value) {
  const bool array_of_objects = value.is_array() && !value.empty() &&
                                std::all_of(value.begin(), value.end(), [](const json& element) {
                                  return element.is_object();
                                });
  if (!array_of_objects) {
    out += value.dump();
    return;
  }
  out += "[\n";
  for (size_t i = 0; i < value.size(); ++i) {
    out += "    " + value[i].dump();
    out += i + 1 < value.size() ? ",\n" : "\n";
  }
  out += "  ]";
}

}  // namespace

std::string format_json_bop_style(const json& value) {
  if (!value.is_object() || value.empty()) return value.dump() + "\n";
  std::string out = "{\n";
  const std::vector<std::string> keys = ordered_keys(value);
  for (size_t i = 0; i < keys.size(); ++i) {
    out += "  " + json(keys[i]).dump() + ": ";
    append_member_value(out, value.at(keys[i]));
    out += i + 1 < keys.size() ? ",\n" : "\n";
  }
  out += "}\n";
  return out;
}

void write_json(const fs::path& file, const json& value) {
  write_file_atomic(file, format_json_bop_style(value));
}

const json& require(const json& value, const std::string& key, const std::string& where,
                    const std::string& what) {
  if (!value.is_object()) throw_input_error(where, "", "an object", value.type_name());
  const auto found = value.find(key);
  if (found == value.end()) throw_input_error(where, key, what, "missing");
  return *found;
}

double read_number(const json& value, const std::string& where) {
  if (!value.is_number()) throw_input_error(where, "", "a number", value.dump());
  return value.get<double>();
}

int read_int(const json& value, const std::string& where) {
  if (!value.is_number_integer()) throw_input_error(where, "", "an integer", value.dump());
  return value.get<int>();
}

void read_number_array(const json& value, int n, double* out, const std::string& where) {
  if (!value.is_array() || static_cast<int>(value.size()) != n) {
    throw_input_error(where, "", "an array of " + std::to_string(n) + " numbers",
                      value.is_array() ? std::to_string(value.size()) + " elements"
                                       : std::string(value.type_name()));
  }
  for (int i = 0; i < n; ++i) out[i] = read_number(value[i], where + "[" + std::to_string(i) + "]");
}

int parse_int_key(const std::string& key, const std::string& where) {
  char* end = nullptr;
  const long parsed = std::strtol(key.c_str(), &end, 10);
  if (key.empty() || *end != '\0' || parsed < 0 || parsed > 1000000000) {
    throw_input_error(where, "key \"" + key + "\"", "a non-negative integer id", key);
  }
  return static_cast<int>(parsed);
}

}  // namespace rdpn
