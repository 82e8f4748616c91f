#pragma once
// Internal to render/models: what a JSON value is, for the "found ..." part of an error about
// models_info.json ("an array of 9 elements", "number 5", a dump cut at 60 characters).
#include <nlohmann/json.hpp>
#include <string>

namespace rdpn {

inline std::string shape_of(const nlohmann::json& value) {
  if (value.is_array()) return "an array of " + std::to_string(value.size()) + " elements";
  std::string dumped = value.dump();
  if (dumped.size() > 60) dumped = dumped.substr(0, 57) + "...";
  return std::string(value.type_name()) + " " + dumped;
}

}  // namespace rdpn
