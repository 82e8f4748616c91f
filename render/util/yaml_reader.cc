#include "render/util/yaml_reader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "render/util/error.h"

namespace rdpn::yaml {
namespace fs = std::filesystem;

namespace {

int line_of(const YAML::Node& node) {
  return node.Mark().line + 1;
}

// The text of a mapping key: the scalar itself, or the YAML of a complex key ("? [a, b]: 1"),
// which then matches no expected key and is reported as unknown (never a YAML exception).
std::string key_text(const YAML::Node& key) {
  return key.IsScalar() ? key.Scalar() : YAML::Dump(key);
}

// Throws for the first key that one mapping holds twice, searching the whole tree.
void check_unique_keys(const Context& ctx, const std::string& path, const YAML::Node& node) {
  if (node.IsSequence()) {
    for (size_t i = 0; i < node.size(); ++i) {
      check_unique_keys(ctx, path + "[" + std::to_string(i) + "]", node[i]);
    }
    return;
  }
  if (!node.IsMap()) return;
  std::map<std::string, int> first_line;
  for (const auto& item : node) {
    const std::string key = key_text(item.first);
    const auto [seen, inserted] = first_line.emplace(key, line_of(item.first));
    if (!inserted) {
      throw_input_error(ctx.file, where(join(path, key), item.first), "each key once per mapping",
                        "'" + key + "' again (first on line " + std::to_string(seen->second) + ")");
    }
    check_unique_keys(ctx, join(path, key), item.second);
  }
}

}  // namespace

YAML::Node parse(const Context& ctx, const std::string& text) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& error) {
    throw_input_error(ctx.file, "", "valid YAML", error.what());
  }
  check_unique_keys(ctx, "", root);
  return root;
}

std::string join(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string where(const std::string& path, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  if (mark.line < 0) return path;
  return path + " (line " + std::to_string(mark.line + 1) + ")";
}

std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list of " + std::to_string(node.size());
  return "a map";
}

std::string format_number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%g", value);
  return buffer;
}

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1] ? 1 : 0)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string unknown_key(const std::string& key, const std::vector<std::string>& known) {
  std::string closest;
  size_t best = std::numeric_limits<size_t>::max();
  for (const std::string& name : known) {
    const size_t d = edit_distance(key, name);
    if (d < best) best = d, closest = name;
  }
  std::string found = "unknown key '" + key + "'";
  if (best <= 3) found += " (did you mean '" + closest + "'?)";
  return found;
}

void fail(const Context& ctx, const std::string& path, const YAML::Node& node,
          const std::string& expected) {
  throw_input_error(ctx.file, where(path, node), expected, describe(node));
}

void check_map(const Context& ctx, const std::string& path, const YAML::Node& node,
               const std::vector<std::string>& allowed) {
  if (!node.IsMap()) fail(ctx, path, node, "a map of keys");
  for (const auto& item : node) {
    const std::string key = key_text(item.first);
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string list;
    for (const std::string& name : allowed) list += (list.empty() ? "" : ", ") + name;
    throw_input_error(ctx.file, where(join(path, key), item.first), "one of: " + list,
                      unknown_key(key, allowed));
  }
}

double as_number(const Context& ctx, const std::string& path, const YAML::Node& node) {
  double value = 0;
  if (!node.IsScalar() || !YAML::convert<double>::decode(node, value) || !std::isfinite(value)) {
    fail(ctx, path, node, "a number");
  }
  return value;
}

long long as_integer(const Context& ctx, const std::string& path, const YAML::Node& node) {
  long long value = 0;
  if (!node.IsScalar() || !YAML::convert<long long>::decode(node, value)) {
    fail(ctx, path, node, "an integer");
  }
  return value;
}

bool as_bool(const Context& ctx, const std::string& path, const YAML::Node& node) {
  bool value = false;
  if (!node.IsScalar() || !YAML::convert<bool>::decode(node, value)) {
    fail(ctx, path, node, "true or false");
  }
  return value;
}

std::string as_string(const Context& ctx, const std::string& path, const YAML::Node& node) {
  if (!node.IsScalar()) fail(ctx, path, node, "a string");
  return node.Scalar();
}

fs::path resolve_path(const Context& ctx, const std::string& path, const YAML::Node& node) {
  const fs::path value = as_string(ctx, path, node);
  if (value.empty()) fail(ctx, path, node, "a path");
  return value.is_absolute() ? value : (ctx.base_dir / value).lexically_normal();
}

void read_number(const Context& ctx, const std::string& parent, const YAML::Node& map,
                 const std::string& key, double& out, double lo, double hi) {
  const YAML::Node node = map[key];
  if (!node) return;
  const std::string path = join(parent, key);
  const double value = as_number(ctx, path, node);
  if (value < lo || value > hi) {
    fail(ctx, path, node, "a number in [" + format_number(lo) + ", " + format_number(hi) + "]");
  }
  out = value;
}

void read_float(const Context& ctx, const std::string& parent, const YAML::Node& map,
                const std::string& key, float& out, double lo, double hi) {
  double value = out;
  read_number(ctx, parent, map, key, value, lo, hi);
  out = static_cast<float>(value);
}

void read_int(const Context& ctx, const std::string& parent, const YAML::Node& map,
              const std::string& key, int& out, int lo, int hi) {
  const YAML::Node node = map[key];
  if (!node) return;
  const std::string path = join(parent, key);
  const long long value = as_integer(ctx, path, node);
  if (value < lo || value > hi) {
    fail(ctx, path, node, "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  out = static_cast<int>(value);
}

void read_bool(const Context& ctx, const std::string& parent, const YAML::Node& map,
               const std::string& key, bool& out) {
  const YAML::Node node = map[key];
  if (!node) return;
  out = as_bool(ctx, join(parent, key), node);
}

void read_string(const Context& ctx, const std::string& parent, const YAML::Node& map,
                 const std::string& key, std::string& out) {
  const YAML::Node node = map[key];
  if (!node) return;
  out = as_string(ctx, join(parent, key), node);
}

void read_choice(const Context& ctx, const std::string& parent, const YAML::Node& map,
                 const std::string& key, std::string& out,
                 const std::vector<std::string>& choices) {
  const YAML::Node node = map[key];
  if (!node) return;
  const std::string path = join(parent, key);
  const std::string value = node.IsScalar() ? node.Scalar() : std::string();
  if (std::find(choices.begin(), choices.end(), value) == choices.end()) {
    std::string list;
    for (const std::string& c : choices) list += (list.empty() ? "" : ", ") + c;
    fail(ctx, path, node, "one of " + list);
  }
  out = value;
}

void read_range(const Context& ctx, const std::string& parent, const YAML::Node& map,
                const std::string& key, Range& out, double lo, double hi) {
  const YAML::Node node = map[key];
  if (!node) return;
  const std::string path = join(parent, key);
  const std::string expected =
      "a number or [min, max] with " + format_number(lo) + " <= min <= max <= " + format_number(hi);
  Range range;
  if (node.IsScalar()) {
    range.min = range.max = as_number(ctx, path, node);
  } else if (node.IsSequence() && node.size() == 2) {
    range.min = as_number(ctx, path, node[0]);
    range.max = as_number(ctx, path, node[1]);
  } else {
    fail(ctx, path, node, expected);
  }
  if (!(lo <= range.min && range.min <= range.max && range.max <= hi)) {
    throw_input_error(ctx.file, where(path, node), expected,
                      "[" + format_number(range.min) + ", " + format_number(range.max) + "]");
  }
  out = range;
}

void read_int_range(const Context& ctx, const std::string& parent, const YAML::Node& map,
                    const std::string& key, IntRange& out, int lo, int hi) {
  const YAML::Node node = map[key];
  if (!node) return;
  const std::string path = join(parent, key);
  const std::string expected = "an integer or [min, max] with " + std::to_string(lo) +
                               " <= min <= max <= " + std::to_string(hi);
  long long a = 0, b = 0;
  if (node.IsScalar()) {
    a = b = as_integer(ctx, path, node);
  } else if (node.IsSequence() && node.size() == 2) {
    a = as_integer(ctx, path, node[0]);
    b = as_integer(ctx, path, node[1]);
  } else {
    fail(ctx, path, node, expected);
  }
  if (!(lo <= a && a <= b && b <= hi)) {
    throw_input_error(ctx.file, where(path, node), expected,
                      "[" + std::to_string(a) + ", " + std::to_string(b) + "]");
  }
  out = {static_cast<int>(a), static_cast<int>(b)};
}

void read_float_range(const Context& ctx, const std::string& parent, const YAML::Node& map,
                      const std::string& key, float& lo_out, float& hi_out, double lo, double hi) {
  Range range{lo_out, hi_out};
  read_range(ctx, parent, map, key, range, lo, hi);
  lo_out = static_cast<float>(range.min);
  hi_out = static_cast<float>(range.max);
}

// ---------------------------------------------------------------------------------------------

Section::Section(const Context& ctx, const YAML::Node& node, std::string path)
    : ctx_(ctx), node_(node), path_(std::move(path)) {
  if (node_ && !node_.IsNull() && !node_.IsMap()) fail(ctx_, path_, node_, "a map of keys");
}

YAML::Node Section::key(const std::string& name) {
  known_.push_back(name);
  const YAML::Node& map = node_;  // const: a lookup never inserts
  if (!map || !map.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  return map[name];
}

void Section::get(const std::string& name, bool& out) {
  const YAML::Node node = key(name);
  if (node) out = as_bool(ctx_, join(path_, name), node);
}

namespace {

// "an integer in [lo, hi]", "an integer >= lo" or "an integer <= hi"; a bound equal to `free_lo`
// or `free_hi` is no bound.
template <typename T>
std::string integer_limits(T lo, T hi, T free_lo, T free_hi) {
  std::string text = "an integer";
  if (lo != free_lo && hi != free_hi) {
    text += " in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  } else if (lo != free_lo) {
    text += " >= " + std::to_string(lo);
  } else if (hi != free_hi) {
    text += " <= " + std::to_string(hi);
  }
  return text;
}

}  // namespace

void Section::get(const std::string& name, int& out, int lo, int hi) {
  const YAML::Node node = key(name);
  if (!node) return;
  const long long value = as_integer(ctx_, join(path_, name), node);
  if (value < lo || value > hi) {
    fail(ctx_, join(path_, name), node,
         integer_limits(lo, hi, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
  }
  out = static_cast<int>(value);
}

void Section::get(const std::string& name, int64_t& out, int64_t lo, int64_t hi) {
  const YAML::Node node = key(name);
  if (!node) return;
  const long long value = as_integer(ctx_, join(path_, name), node);
  if (value < lo || value > hi) {
    fail(ctx_, join(path_, name), node,
         integer_limits(lo, hi, std::numeric_limits<int64_t>::min(),
                        std::numeric_limits<int64_t>::max()));
  }
  out = value;
}

void Section::get(const std::string& name, uint64_t& out) {
  int64_t value =
      static_cast<int64_t>(std::min<uint64_t>(out, std::numeric_limits<int64_t>::max()));
  get(name, value, 0, std::numeric_limits<int64_t>::max());
  out = static_cast<uint64_t>(value);
}

void Section::get(const std::string& name, double& out, double lo, double hi) {
  const YAML::Node node = key(name);
  if (!node) return;
  const double value = as_number(ctx_, join(path_, name), node);
  if (value < lo || value > hi) {
    std::string expected = "a number";
    if (lo != -std::numeric_limits<double>::max() && hi != std::numeric_limits<double>::max()) {
      expected += " in [" + format_number(lo) + ", " + format_number(hi) + "]";
    } else if (lo != -std::numeric_limits<double>::max()) {
      expected += " >= " + format_number(lo);
    } else {
      expected += " <= " + format_number(hi);
    }
    fail(ctx_, join(path_, name), node, expected);
  }
  out = value;
}

void Section::get(const std::string& name, std::string& out) {
  const YAML::Node node = key(name);
  if (node) out = as_string(ctx_, join(path_, name), node);
}

void Section::get(const std::string& name, std::vector<std::string>& out) {
  const YAML::Node node = key(name);
  if (!node) return;
  const std::string path = join(path_, name);
  if (!node.IsSequence()) fail(ctx_, path, node, "a list of strings");
  std::vector<std::string> values;
  for (const YAML::Node& item : node) values.push_back(as_string(ctx_, path, item));
  out = values;
}

void Section::get(const std::string& name, std::vector<int>& out, int lo, int hi) {
  const YAML::Node node = key(name);
  if (!node) return;
  const std::string path = join(path_, name);
  if (!node.IsSequence()) fail(ctx_, path, node, "a list of integers");
  std::vector<int> values;
  for (const YAML::Node& item : node) {
    const long long value = as_integer(ctx_, path, item);
    if (value < lo || value > hi) {
      fail(ctx_, path, item,
           "integers in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    values.push_back(static_cast<int>(value));
  }
  out = values;
}

void Section::get_choice(const std::string& name, std::string& out,
                         const std::vector<std::string>& choices) {
  key(name);
  read_choice(ctx_, path_, node_ && node_.IsMap() ? node_ : YAML::Node(), name, out, choices);
}

void Section::get_choice(const std::string& name, const char* yes, const char* no, bool& out) {
  std::string word = out ? yes : no;
  get_choice(name, word, {yes, no});
  out = word == yes;
}

void Section::finish() const {
  if (!node_ || !node_.IsMap()) return;
  for (const auto& item : node_) {
    const std::string key = key_text(item.first);
    if (std::find(known_.begin(), known_.end(), key) != known_.end()) continue;
    std::string list;
    for (const std::string& name : known_) list += (list.empty() ? "" : ", ") + name;
    throw_input_error(ctx_.file, where(join(path_, key), item.first), "one of: " + list,
                      unknown_key(key, known_));
  }
}

}  // namespace rdpn::yaml
