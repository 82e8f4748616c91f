#pragma once
// JSON files with the error policy: parse errors and wrong fields name the file and the field.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace rdpn {

/// Parses a JSON file; throws rdpn::Error "FILE: expected valid JSON, found <parser message>".
nlohmann::json read_json(const std::filesystem::path& file);

/// Writes `value` atomically in the layout of BOP's own files: a top-level object with one member
/// per line; a member whose value is an array of objects gets one element per line. Top-level
/// keys that are all integers are written in numeric order ("2" before "10"). Numbers use
/// nlohmann's shortest round-trip form, so equal values give equal bytes.
void write_json(const std::filesystem::path& file, const nlohmann::json& value);
/// The same text, returned instead of written.
std::string format_json_bop_style(const nlohmann::json& value);

/// Returns value[key], throwing "WHERE: KEY: expected <what>, found missing" when absent.
const nlohmann::json& require(const nlohmann::json& value, const std::string& key,
                              const std::string& where, const std::string& what);

/// Reads a number array of exactly n numbers (e.g. cam_K, cam_R_m2c) into out[0..n); throws
/// rdpn::Error naming `where` otherwise.
void read_number_array(const nlohmann::json& value, int n, double* out, const std::string& where);

/// A number (integer or float); throws rdpn::Error naming `where` otherwise.
double read_number(const nlohmann::json& value, const std::string& where);
/// An integer; throws rdpn::Error naming `where` otherwise.
int read_int(const nlohmann::json& value, const std::string& where);

/// Parses an integer key such as "12" of BOP's per-image maps; throws naming `where`.
int parse_int_key(const std::string& key, const std::string& where);

}  // namespace rdpn
