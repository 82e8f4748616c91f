#include "render/raycast/visibility_mode.h"

#include "render/util/error.h"

namespace rdpn {

VisibilityMode parse_visibility_mode(const std::string& text, const std::string& where) {
  if (text == "bop19") return VisibilityMode::kBop19;
  if (text == "partition") return VisibilityMode::kPartition;
  throw_input_error(where, "", "bop19 or partition", "\"" + text + "\"");
}

const char* visibility_mode_name(VisibilityMode mode) {
  return mode == VisibilityMode::kBop19 ? "bop19" : "partition";
}

}  // namespace rdpn
