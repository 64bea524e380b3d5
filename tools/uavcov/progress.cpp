#include "progress.h"

#include <unistd.h>

#include <cstdio>
#include <spdlog/spdlog.h>

namespace uavcov::cli {

bool stderr_is_terminal() { return ::isatty(2) == 1; }

ProgressMode progress_mode() { return stderr_is_terminal() ? ProgressMode::Terminal : ProgressMode::Log; }

ProgressLine::ProgressLine(std::string label, ProgressMode mode, std::function<Clock::time_point()> now,
                           std::function<void(const std::string&, bool)> out)
    : label_(std::move(label)), mode_(mode), now_(std::move(now)), out_(std::move(out)) {
  if (!now_) now_ = [] { return Clock::now(); };
  if (!out_)
    out_ = [](const std::string& line, bool redraw) {
      if (redraw) {
        std::fprintf(stderr, "\r%s   ", line.c_str());
        std::fflush(stderr);
      } else {
        spdlog::info("{}", line);
      }
    };
}

ProgressLine::~ProgressLine() {
  if (mode_ == ProgressMode::Terminal && drawn_) std::fprintf(stderr, "\n");
  // A log's last word: where the work ended, unless the last line said it already.
  if (mode_ == ProgressMode::Log && started_ && !last_shown_) out_(text(last_p_, last_total_, now_()), false);
}

std::string ProgressLine::text(const TrainProgress& p, int total, Clock::time_point now) const {
  // The rate from the first update on: a run's start-up (discovery, a fleet's joins) is no
  // episode, and counting it made the first ETA of a 73 s run "66:12".
  const double s = std::chrono::duration<double>(now - first_t_).count();
  const int done = p.episode - first_episode_;
  const double rate = started_ && s > 0 && done > 0 ? done / s : 0.0;
  char rate_s[32] = "?", eta[32] = "?";
  if (rate > 0) std::snprintf(rate_s, sizeof rate_s, "%.1f", rate);
  if (total > 0 && rate > 0 && s >= 1.0) {  // a rate of less than a second is no forecast
    const int left = static_cast<int>((total - p.episode) / rate + 0.5);
    std::snprintf(eta, sizeof eta, "%d:%02d", left / 60, left % 60);
  }
  char buf[256];
  if (total > 0)
    std::snprintf(buf, sizeof buf, "%s episode %d/%d  T %.1f s  best %.1f s  %s episodes/s  ETA %s (at most)",
                  label_.c_str(), p.episode, total, p.T, p.T_best, rate_s, eta);
  else
    std::snprintf(buf, sizeof buf, "%s episode %d  T %.1f s  best %.1f s  %s episodes/s", label_.c_str(), p.episode, p.T,
                  p.T_best, rate_s);
  return buf;
}

void ProgressLine::update(const TrainProgress& p, int total) {
  if (mode_ == ProgressMode::Off) return;
  const auto now = now_();
  if (!started_) {
    started_ = true;
    first_t_ = now;
    first_episode_ = p.episode;
    last_ = now;
  }
  last_p_ = p;
  last_total_ = total;
  const bool finished = total > 0 && p.episode >= total;
  const auto every = mode_ == ProgressMode::Terminal ? std::chrono::milliseconds(200)
                                                     : std::chrono::duration_cast<std::chrono::milliseconds>(kProgressLogEvery);
  if (drawn_ && now - last_ < every && !finished) {
    last_shown_ = false;
    return;
  }
  if (mode_ == ProgressMode::Log && !drawn_ && !finished) {  // the first log line after 10 s, not at once
    drawn_ = true;
    last_shown_ = false;
    return;
  }
  last_ = now;
  drawn_ = true;
  last_shown_ = true;
  out_(text(p, total, now), mode_ == ProgressMode::Terminal);
}

}  // namespace uavcov::cli
