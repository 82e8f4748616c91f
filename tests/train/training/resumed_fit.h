#pragma once
// The shape every resume test shares: a run trained straight through, the same run stopped after
// a few steps and resumed, and the check that the two logged the same loss at every step.
#include <cstdint>
#include <functional>
#include <string>

#include "train/training/config.h"
#include "train/training/trainer.h"

namespace rdpn::train::test {

/// The three fits of a resume test.
struct ResumedFit {
  FitResult straight;  // uninterrupted, into the config's run.out
  FitResult first;     // the copy, stopped after stop_after steps
  FitResult resumed;   // the copy, resumed to the end
};

/// How a resume test's copy of the run differs from the straight one: `copy` changes it before
/// its first fit, `before_resume` between the stop and the resume. Either may change how the run
/// executes (loader threads, kept checkpoints); a changed training is refused by fit on resume.
struct CopyChanges {
  std::function<void(TrainConfig&)> copy;
  std::function<void(TrainConfig&)> before_resume;
};

/// Trains `config` straight through, then a copy into `split_out` stopped after `stop_after`
/// steps (a checkpoint), then resumes the copy to the end. Progress off. Expects each fit's first
/// and last steps.
ResumedFit fit_stopped_and_resumed(const TrainConfig& config, const std::string& split_out,
                                   int64_t stop_after, const CopyChanges& changes = {});

/// Expects the stopped and the resumed fit to have logged, step by step, the straight fit's
/// losses exactly (bit for bit). Also expects the straight fit's losses to change from step to
/// step, so that equal losses say the same steps were taken.
void expect_same_losses(const ResumedFit& fits);

}  // namespace rdpn::train::test
