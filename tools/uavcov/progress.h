// The training progress of `train`, `eval --trained`, `launch --train` and `coordinator
// --train`: episode / N_T, last and best T, episodes/s and ETA. On a terminal, one line
// redrawn at most five times a second on stderr; elsewhere (a log file, Slurm, a pipe), a log
// line at info level every 10 s and one at the end.
#pragma once
#include <chrono>
#include <functional>
#include <string>

#include "uavcov/training.h"

namespace uavcov::cli {

enum class ProgressMode {
  Off,
  Terminal,  // redrawn in place on stderr
  Log,       // spdlog info lines every kProgressLogEvery
};
constexpr std::chrono::seconds kProgressLogEvery{10};
// Terminal if stderr is one, else Log.
ProgressMode progress_mode();

class ProgressLine {
 public:
  using Clock = std::chrono::steady_clock;
  // `now` and `out` (a line, and whether it is redrawn in place) default to the steady
  // clock and to stderr (Terminal) or spdlog (Log); tests give their own.
  ProgressLine(std::string label, ProgressMode mode, std::function<Clock::time_point()> now = {},
               std::function<void(const std::string&, bool)> out = {});
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  // `total`: N_T (0 if unknown).
  void update(const TrainProgress& p, int total);
  bool on() const { return mode_ != ProgressMode::Off; }
  // The text of one line (also what the log gets).
  std::string text(const TrainProgress& p, int total, Clock::time_point now) const;

 private:
  std::string label_;
  ProgressMode mode_;
  std::function<Clock::time_point()> now_;
  std::function<void(const std::string&, bool)> out_;
  bool drawn_ = false;
  bool started_ = false;  // the first update: the rate counts from there (not from start-up)
  Clock::time_point first_t_{}, last_{};
  int first_episode_ = 0;
  TrainProgress last_p_{};
  int last_total_ = 0;
  bool last_shown_ = true;
};

bool stderr_is_terminal();

}  // namespace uavcov::cli
