// The training progress line shown on a terminal by `train`, `eval --trained`, `launch
// --train` and `coordinator --train`: episode / N_T, last and best T, episodes/s and ETA,
// redrawn at most five times a second on stderr.
#pragma once
#include <chrono>
#include <string>

#include "uavcov/training.h"

namespace uavcov::cli {

class ProgressLine {
 public:
  // Shown only if `on` (callers pass whether stderr is a terminal).
  ProgressLine(std::string label, bool on);
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  // `total`: N_T (0 if unknown).
  void update(const TrainProgress& p, int total);
  bool on() const { return on_; }

 private:
  std::string label_;
  bool on_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point t0_, last_{};
};

bool stderr_is_terminal();

}  // namespace uavcov::cli
