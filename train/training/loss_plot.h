#pragma once
// Loss curves as a PNG (OpenCV drawing): one coloured line per series against the step, log10
// vertical axis, with a legend.
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace rdpn::train {

struct LossSeries {
  std::string name;
  std::vector<double> values;  // one per step of `steps`; non-positive values are skipped
};

/// Writes the plot atomically; a plot with fewer than two steps is still written (axes only).
void write_loss_plot(const std::filesystem::path& file, const std::vector<int64_t>& steps,
                     const std::vector<LossSeries>& series);

}  // namespace rdpn::train
