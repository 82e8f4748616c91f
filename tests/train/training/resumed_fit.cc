#include "tests/train/training/resumed_fit.h"

#include <gtest/gtest.h>

#include <vector>

namespace rdpn::train::test {

ResumedFit fit_stopped_and_resumed(const TrainConfig& config, const std::string& split_out,
                                   int64_t stop_after, const CopyChanges& changes) {
  FitOptions options;
  options.progress = false;
  ResumedFit fits;
  fits.straight = fit(config, options);
  TrainConfig split = config;
  split.run.out = split_out;
  if (changes.copy) changes.copy(split);
  options.stop_after = stop_after;
  fits.first = fit(split, options);
  EXPECT_EQ(fits.first.first_step, 1);
  EXPECT_EQ(fits.first.last_step, stop_after);
  if (changes.before_resume) changes.before_resume(split);
  options.stop_after = -1;
  options.resume = true;
  fits.resumed = fit(split, options);
  EXPECT_EQ(fits.resumed.first_step, stop_after + 1);
  EXPECT_EQ(fits.resumed.last_step, fits.straight.last_step);
  return fits;
}

void expect_same_losses(const ResumedFit& fits) {
  const std::vector<double>& straight = fits.straight.total_losses;
  const std::vector<double>& first = fits.first.total_losses;
  const std::vector<double>& resumed = fits.resumed.total_losses;
  ASSERT_FALSE(straight.empty());
  ASSERT_EQ(first.size() + resumed.size(), straight.size());
  for (size_t i = 1; i < straight.size(); ++i)
    EXPECT_NE(straight[i], straight[i - 1]) << "step " << i + 1;
  for (size_t i = 0; i < straight.size(); ++i) {
    const double logged = i < first.size() ? first[i] : resumed[i - first.size()];
    EXPECT_EQ(logged, straight[i]) << "step " << i + 1;
  }
}

}  // namespace rdpn::train::test
