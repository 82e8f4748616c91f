// The verification table (verify_table.h) and the number format of its cells (format_value.h).
#include "render/verify/verify_table.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "render/verify/format_value.h"

namespace rdpn {

std::string format_value(double value) {
  if (std::isinf(value)) return "inf";
  if (value == std::round(value) && std::abs(value) < 1e9) {
    return std::to_string(static_cast<long long>(value));
  }
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.4g", value);
  return buffer;
}

namespace {

std::string worst_text(const CheckRow& row) {
  if (row.checked == 0) return "-";
  return format_value(row.worst) + (row.error_unit.empty() ? "" : " " + row.error_unit);
}

std::string summary_line(const VerifyResult& r) {
  std::ostringstream out;
  out << r.scenes << " scenes, " << r.images.size() << " images, " << r.instances << " instances, "
      << r.labelled_pixels << " labelled pixels; K = " << r.anchors_k
      << (r.anchors_from_file ? " (anchors.json)" : " (computed: no anchors.json)") << "; "
      << format_value(r.seconds) << " s. " << (r.passed() ? "PASS" : "FAIL") << ": " << r.failures()
      << " failures";
  return out.str();
}

}  // namespace

std::string format_verify_table(const VerifyResult& result) {
  size_t name_width = 5;
  for (const CheckRow& row : result.rows) name_width = std::max(name_width, row.name.size());
  std::ostringstream out;
  char line[512];
  std::snprintf(line, sizeof(line), "%-*s  %10s %-9s %8s  %-14s %s\n", int(name_width), "check",
                "checked", "", "failures", "worst", "threshold");
  out << line;
  for (const CheckRow& row : result.rows) {
    std::snprintf(line, sizeof(line), "%-*s  %10lld %-9s %8lld  %-14s %s\n", int(name_width),
                  row.name.c_str(), static_cast<long long>(row.checked), row.unit.c_str(),
                  static_cast<long long>(row.failures), worst_text(row).c_str(),
                  row.threshold.c_str());
    out << line;
  }
  for (const CheckRow& row : result.rows) {
    if (row.passed()) continue;
    out << "\nFAILED " << row.name << ": " << row.failures << " of " << row.checked << " "
        << row.unit << "\n";
    for (const std::string& example : row.examples) out << "  " << example << "\n";
    if (row.failures > static_cast<int64_t>(row.examples.size())) {
      out << "  ... and " << row.failures - static_cast<int64_t>(row.examples.size()) << " more\n";
    }
  }
  out << "\n" << summary_line(result) << "\n";
  return out.str();
}

std::string format_verify_markdown(const VerifyResult& result) {
  std::ostringstream out;
  out << "| check | checked | failures | worst | threshold |\n|---|---:|---:|---:|---|\n";
  for (const CheckRow& row : result.rows) {
    out << "| " << row.name << " | " << row.checked << " " << row.unit << " | "
        << (row.passed() ? "0" : "**" + std::to_string(row.failures) + "**") << " | "
        << worst_text(row) << " | " << row.threshold << " |\n";
  }
  for (const CheckRow& row : result.rows) {
    if (row.passed()) continue;
    out << "\n**Failed: " << row.name << "** (" << row.failures << " of " << row.checked << " "
        << row.unit << ")\n\n";
    for (const std::string& example : row.examples) out << "- " << example << "\n";
    if (row.failures > static_cast<int64_t>(row.examples.size())) {
      out << "- ... and " << row.failures - static_cast<int64_t>(row.examples.size()) << " more\n";
    }
  }
  out << "\n" << summary_line(result) << "\n";
  return out.str();
}

}  // namespace rdpn
