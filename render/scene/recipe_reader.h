#pragma once
// Reads scene recipes (scenes/*.yaml) into the schema of recipe.h with the project's validating
// YAML reader (render/util/yaml_reader.h): an unknown, repeated or mistyped key, a wrong type or
// a value out of range is an rdpn::Error naming the recipe file, the key path with its line
// (e.g. "camera.radius_mm (line 12)") and what was expected.
#include <filesystem>
#include <string>

#include "render/scene/recipe.h"

namespace rdpn {

/// Reads and validates a recipe file. Throws rdpn::Error naming the file and the key.
Recipe load_recipe(const std::filesystem::path& file);

/// The same from YAML text; `file` names it in errors and anchors relative paths.
Recipe parse_recipe(const std::string& yaml_text, const std::filesystem::path& file);

}  // namespace rdpn
