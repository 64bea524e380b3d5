#include "progress.h"

#include <unistd.h>

#include <cstdio>

namespace uavcov::cli {

bool stderr_is_terminal() { return ::isatty(2) == 1; }

ProgressLine::ProgressLine(std::string label, bool on)
    : label_(std::move(label)), on_(on), t0_(std::chrono::steady_clock::now()) {}

ProgressLine::~ProgressLine() {
  if (drawn_) std::fprintf(stderr, "\n");
}

void ProgressLine::update(const TrainProgress& p, int total) {
  if (!on_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_ < std::chrono::milliseconds(200) && !(total > 0 && p.episode >= total)) return;
  last_ = now;
  drawn_ = true;
  const double s = std::chrono::duration<double>(now - t0_).count();
  const double rate = s > 0 ? p.episode / s : 0.0;
  char eta[32] = "?";
  if (total > 0 && rate > 0) {
    const int left = static_cast<int>((total - p.episode) / rate);
    std::snprintf(eta, sizeof eta, "%d:%02d", left / 60, left % 60);
  }
  std::fprintf(stderr, "\r%s episode %d/%d  T %.1f s  best %.1f s  %.0f episodes/s  ETA %s (at most)   ", label_.c_str(),
               p.episode, total, p.T, p.T_best, rate, eta);
  std::fflush(stderr);
}

}  // namespace uavcov::cli
