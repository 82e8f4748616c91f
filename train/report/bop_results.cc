#include "train/report/bop_results.h"

#include <charconv>
#include <cmath>
#include <map>
#include <utility>

#include "render/util/atomic_file.h"
#include "render/util/error.h"

namespace rdpn::report {
namespace {

// Shortest representation that parses back to the same double (std::to_chars).
void append_number(std::string& out, double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out.append(buffer, result.ptr);
}

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}

std::string trim(const std::string& text) {
  size_t begin = 0, end = text.size();
  while (begin < end && is_space(text[begin])) ++begin;
  while (end > begin && is_space(text[end - 1])) --end;
  return text.substr(begin, end - begin);
}

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts(1);
  for (char c : text) {
    if (c == separator) {
      parts.emplace_back();
    } else {
      parts.back() += c;
    }
  }
  return parts;
}

std::vector<std::string> split_whitespace(const std::string& text) {
  std::vector<std::string> words;
  std::string word;
  for (char c : text) {
    if (is_space(c)) {
      if (!word.empty()) words.push_back(std::move(word));
      word.clear();
    } else {
      word += c;
    }
  }
  if (!word.empty()) words.push_back(std::move(word));
  return words;
}

/// "'text'" for error messages, shortened.
std::string quoted(const std::string& text) {
  return "\"" + (text.size() > 60 ? text.substr(0, 57) + "..." : text) + "\"";
}

bool parse_double(const std::string& word, double& value) {
  const char* begin = word.data();
  const char* end = word.data() + word.size();
  if (begin != end && *begin == '+') ++begin;  // Python's float() accepts a leading '+'
  const auto result = std::from_chars(begin, end, value);
  return begin != end && result.ec == std::errc() && result.ptr == end;
}

int parse_id(const std::string& text, const std::string& file, const std::string& field) {
  const std::string word = trim(text);
  int value = 0;
  const auto result = std::from_chars(word.data(), word.data() + word.size(), value);
  if (word.empty() || result.ec != std::errc() || result.ptr != word.data() + word.size() ||
      value < 0) {
    throw_input_error(file, field, "a non-negative integer", quoted(word));
  }
  return value;
}

double parse_scalar(const std::string& text, const std::string& file, const std::string& field) {
  const std::string word = trim(text);
  double value = 0;
  if (!parse_double(word, value) || !std::isfinite(value)) {
    throw_input_error(file, field, "a finite number", quoted(word));
  }
  return value;
}

void parse_numbers(const std::string& text, int n, double* out, const std::string& file,
                   const std::string& field) {
  const std::vector<std::string> words = split_whitespace(text);
  if (static_cast<int>(words.size()) != n) {
    throw_input_error(file, field, std::to_string(n) + " numbers separated by spaces",
                      std::to_string(words.size()) + " (" + quoted(trim(text)) + ")");
  }
  for (int i = 0; i < n; ++i) {
    if (!parse_double(words[i], out[i]) || !std::isfinite(out[i])) {
      throw_input_error(file, field + "[" + std::to_string(i) + "]", "a finite number",
                        quoted(words[i]));
    }
  }
}

}  // namespace

std::string format_bop_results(const std::vector<PoseEstimate>& estimates,
                               const std::string& where) {
  std::map<std::pair<int, int>, double> image_time;
  std::string out = std::string(kBopResultsHeader) + "\n";
  for (size_t i = 0; i < estimates.size(); ++i) {
    const PoseEstimate& e = estimates[i];
    const std::string name = "estimate " + std::to_string(i);
    if (e.scene_id < 0 || e.im_id < 0 || e.obj_id < 0) {
      throw_input_error(where, name, "non-negative scene_id, im_id, obj_id",
                        std::to_string(e.scene_id) + ", " + std::to_string(e.im_id) + ", " +
                            std::to_string(e.obj_id));
    }
    const bool finite = std::isfinite(e.score) && std::isfinite(e.time_s) &&
                        e.cam_from_obj.R.allFinite() && e.cam_from_obj.t_mm.allFinite();
    if (!finite) throw_input_error(where, name, "finite score, R, t and time", "a NaN or inf");
    const auto [it, inserted] = image_time.emplace(std::make_pair(e.scene_id, e.im_id), e.time_s);
    if (!inserted && it->second != e.time_s) {
      std::string found;
      append_number(found, it->second);
      found += " and ";
      append_number(found, e.time_s);
      throw_input_error(where,
                        name + " (scene_id " + std::to_string(e.scene_id) + ", im_id " +
                            std::to_string(e.im_id) + "): time",
                        "the same time for every estimate of one image", found);
    }
    out += std::to_string(e.scene_id) + "," + std::to_string(e.im_id) + "," +
           std::to_string(e.obj_id) + ",";
    append_number(out, e.score);
    out += ",";
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        if (r + c > 0) out += " ";
        append_number(out, e.cam_from_obj.R(r, c));
      }
    }
    out += ",";
    for (int j = 0; j < 3; ++j) {
      if (j > 0) out += " ";
      append_number(out, e.cam_from_obj.t_mm(j));
    }
    out += ",";
    append_number(out, e.time_s);
    out += "\n";
  }
  return out;
}

void write_bop_results(const std::filesystem::path& file,
                       const std::vector<PoseEstimate>& estimates) {
  write_file_atomic(file, format_bop_results(estimates, file.string()));
}

std::vector<PoseEstimate> read_bop_results(const std::filesystem::path& file) {
  const std::string text = read_file(file);
  const std::string name = file.string();
  std::vector<PoseEstimate> estimates;
  const std::vector<std::string> lines = split(text, '\n');
  for (size_t index = 0; index < lines.size(); ++index) {
    const std::string line = trim(lines[index]);
    const std::string where = "line " + std::to_string(index + 1);
    if (line.empty()) continue;
    if (index == 0 && line.find(kBopResultsHeader) != std::string::npos) continue;
    if (index == 0 && line.rfind("scene_id", 0) == 0) {
      throw_input_error(name, where + ": header", quoted(kBopResultsHeader), quoted(line));
    }
    const std::vector<std::string> fields = split(line, ',');
    if (fields.size() != 7) {
      throw_input_error(name, where,
                        "7 comma-separated fields (scene_id,im_id,obj_id,score,R,t,time)",
                        std::to_string(fields.size()) + " fields");
    }
    PoseEstimate e;
    e.scene_id = parse_id(fields[0], name, where + ": scene_id");
    e.im_id = parse_id(fields[1], name, where + ": im_id");
    e.obj_id = parse_id(fields[2], name, where + ": obj_id");
    e.score = parse_scalar(fields[3], name, where + ": score");
    double r[9], t[3];
    parse_numbers(fields[4], 9, r, name, where + ": R");
    parse_numbers(fields[5], 3, t, name, where + ": t");
    for (int i = 0; i < 9; ++i) e.cam_from_obj.R(i / 3, i % 3) = r[i];
    e.cam_from_obj.t_mm = Eigen::Vector3d(t[0], t[1], t[2]);
    e.time_s = parse_scalar(fields[6], name, where + ": time");
    estimates.push_back(e);
  }
  return estimates;
}

}  // namespace rdpn::report
