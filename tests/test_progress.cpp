// Progress of long work (tools/uavcov/progress.h): on a terminal and in a log, with a clock of
// the test's own.
#include <catch2/catch.hpp>

#include <string>
#include <utility>
#include <vector>

#include "progress.h"

using namespace uavcov;
using namespace uavcov::cli;
using Clock = ProgressLine::Clock;

namespace {
struct Fake {
  Clock::time_point t = Clock::time_point{} + std::chrono::hours(1);
  std::vector<std::pair<std::string, bool>> lines;
};
TrainProgress at(int episode) {
  TrainProgress p;
  p.episode = episode;
  p.T = 150;
  p.T_best = 140;
  return p;
}
}  // namespace

TEST_CASE("progress in a log: a line every 10 s with the rate since the first episode, and the last word at the end") {
  Fake f;
  {
    ProgressLine line("miq", ProgressMode::Log, [&] { return f.t; },
                      [&](const std::string& l, bool redraw) { f.lines.emplace_back(l, redraw); });
    // Start-up took a minute before the first episode: no part of the rate.
    f.t += std::chrono::seconds(60);
    line.update(at(1), 1001);
    CHECK(f.lines.empty());  // nothing at once
    for (int e = 2; e <= 520; ++e) {  // 50 episodes a second
      f.t += std::chrono::milliseconds(20);
      line.update(at(e), 1001);
    }
    REQUIRE(f.lines.size() == 1);  // at 10 s
    CHECK_FALSE(f.lines[0].second);
    CHECK(f.lines[0].first.find("miq episode 501/1001") != std::string::npos);
    CHECK(f.lines[0].first.find("50.0 episodes/s") != std::string::npos);
    CHECK(f.lines[0].first.find("ETA 0:10 (at most)") != std::string::npos);  // 500 episodes left at 50/s
    f.t += std::chrono::seconds(1);
    line.update(at(530), 1001);  // stopped early (training.stop_unchanged): said when it ends
  }
  REQUIRE(f.lines.size() == 2);
  CHECK(f.lines[1].first.find("episode 530/1001") != std::string::npos);
}

TEST_CASE("progress on a terminal: redrawn at once, its first ETA unknown rather than wildly off") {
  Fake f;
  ProgressLine line("miq fleet", ProgressMode::Terminal, [&] { return f.t; },
                    [&](const std::string& l, bool redraw) { f.lines.emplace_back(l, redraw); });
  f.t += std::chrono::seconds(5);  // a fleet's discovery
  line.update(at(1), 4000);
  REQUIRE(f.lines.size() == 1);
  CHECK(f.lines[0].second);
  CHECK(f.lines[0].first.find("ETA ?") != std::string::npos);
  for (int e = 2; e <= 100; ++e) {  // 55 episodes a second
    f.t += std::chrono::microseconds(18182);
    line.update(at(e), 4000);
  }
  const std::string last = f.lines.back().first;
  INFO(last);
  CHECK(last.find("ETA 1:1") != std::string::npos);  // 3,900 left at 55/s: about 71 s
  CHECK(f.lines.size() < 20);  // five redraws a second at most
}

TEST_CASE("progress off draws nothing") {
  Fake f;
  ProgressLine line("x", ProgressMode::Off, [&] { return f.t; },
                    [&](const std::string& l, bool redraw) { f.lines.emplace_back(l, redraw); });
  line.update(at(1), 2);
  line.update(at(2), 2);
  CHECK(f.lines.empty());
  CHECK_FALSE(line.on());
}
