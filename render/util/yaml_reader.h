#pragma once
// The project's one validating YAML reader, for scene recipes (scenes/*.yaml) and training
// configurations (train/configs/*.yaml).
//
// Contract: every error is an rdpn::Error naming the file, the key path with its line
// ("camera.radius_mm (line 12)"), what was expected and what was found. A key that a mapping
// repeats is an error (yaml-cpp would silently keep the first); a key that the reader does not
// know is an error naming the closest known key ("did you mean ..."). Optional keys: the read_*
// functions leave `out` untouched when the key is absent. Key paths join with '.'.
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "render/util/range.h"

namespace rdpn::yaml {

/// The file being read: errors name it; relative paths resolve against base_dir.
struct Context {
  std::string file;
  std::filesystem::path base_dir;
};

/// Parses `text`; throws for invalid YAML and for a key repeated within one mapping (at any
/// depth), naming both lines. An empty document gives a null node.
YAML::Node parse(const Context& ctx, const std::string& text);

/// "parent.key" ("key" when parent is empty).
std::string join(const std::string& parent, const std::string& key);

/// "path (line N)" when the node comes from the file, "path" otherwise (e.g. a --set value).
std::string where(const std::string& path, const YAML::Node& node);

/// What a node is, for "found ...": "'text'", "a list of 3", "a map", "nothing".
std::string describe(const YAML::Node& node);

/// "%g" of a number, for messages.
std::string format_number(double value);

/// Levenshtein distance (insertions, deletions, substitutions of bytes).
size_t edit_distance(const std::string& a, const std::string& b);

/// "unknown key 'KEY'", with " (did you mean 'NAME'?)" when a known name is within 3 edits.
std::string unknown_key(const std::string& key, const std::vector<std::string>& known);

[[noreturn]] void fail(const Context& ctx, const std::string& path, const YAML::Node& node,
                       const std::string& expected);

/// Throws for a node that is not a map, and for any key not in `allowed` (naming the closest).
void check_map(const Context& ctx, const std::string& path, const YAML::Node& node,
               const std::vector<std::string>& allowed);

// Typed values of one node.
double as_number(const Context& ctx, const std::string& path, const YAML::Node& node);  // finite
long long as_integer(const Context& ctx, const std::string& path, const YAML::Node& node);
bool as_bool(const Context& ctx, const std::string& path, const YAML::Node& node);
std::string as_string(const Context& ctx, const std::string& path, const YAML::Node& node);
/// A non-empty path, made absolute against ctx.base_dir when relative.
std::filesystem::path resolve_path(const Context& ctx, const std::string& path,
                                   const YAML::Node& node);

// Optional keys of the map `map` at `parent`, with limits (inclusive).
void read_number(const Context& ctx, const std::string& parent, const YAML::Node& map,
                 const std::string& key, double& out, double lo, double hi);
void read_float(const Context& ctx, const std::string& parent, const YAML::Node& map,
                const std::string& key, float& out, double lo, double hi);
void read_int(const Context& ctx, const std::string& parent, const YAML::Node& map,
              const std::string& key, int& out, int lo, int hi);
void read_bool(const Context& ctx, const std::string& parent, const YAML::Node& map,
               const std::string& key, bool& out);
void read_string(const Context& ctx, const std::string& parent, const YAML::Node& map,
                 const std::string& key, std::string& out);
void read_choice(const Context& ctx, const std::string& parent, const YAML::Node& map,
                 const std::string& key, std::string& out, const std::vector<std::string>& choices);
/// [min, max] or one number; lo <= min <= max <= hi.
void read_range(const Context& ctx, const std::string& parent, const YAML::Node& map,
                const std::string& key, Range& out, double lo, double hi);
void read_int_range(const Context& ctx, const std::string& parent, const YAML::Node& map,
                    const std::string& key, IntRange& out, int lo, int hi);
void read_float_range(const Context& ctx, const std::string& parent, const YAML::Node& map,
                      const std::string& key, float& lo_out, float& hi_out, double lo, double hi);

/// One mapping read key by key: each read marks its key known, and finish() rejects the keys
/// nobody read (with "did you mean"). A missing section is an empty one.
class Section {
 public:
  Section(const Context& ctx, const YAML::Node& node, std::string path);

  const std::string& path() const { return path_; }
  const YAML::Node& node() const { return node_; }
  const Context& context() const { return ctx_; }
  /// The key's node (undefined when absent), marking the key known.
  YAML::Node key(const std::string& name);

  // Typed optional keys (out untouched when absent), with inclusive limits.
  void get(const std::string& name, bool& out);
  void get(const std::string& name, int& out, int lo = std::numeric_limits<int>::min(),
           int hi = std::numeric_limits<int>::max());
  void get(const std::string& name, int64_t& out, int64_t lo = std::numeric_limits<int64_t>::min(),
           int64_t hi = std::numeric_limits<int64_t>::max());
  void get(const std::string& name, uint64_t& out);  // 0 .. 2^63 - 1
  void get(const std::string& name, double& out, double lo = -std::numeric_limits<double>::max(),
           double hi = std::numeric_limits<double>::max());
  void get(const std::string& name, std::string& out);
  void get(const std::string& name, std::vector<std::string>& out);  // a list of strings
  void get(const std::string& name, std::vector<int>& out, int lo = std::numeric_limits<int>::min(),
           int hi = std::numeric_limits<int>::max());  // a list of integers
  /// One of `choices`.
  void get_choice(const std::string& name, std::string& out,
                  const std::vector<std::string>& choices);
  /// A two-valued option spelled as one of two words: out = (word == yes).
  void get_choice(const std::string& name, const char* yes, const char* no, bool& out);

  /// Throws for a key no reader asked for.
  void finish() const;

 private:
  const Context& ctx_;
  YAML::Node node_;
  std::string path_;
  std::vector<std::string> known_;
};

}  // namespace rdpn::yaml
