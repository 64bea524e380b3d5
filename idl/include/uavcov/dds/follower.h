// What the world and every agent process do alike with the coordinator's episode control:
// announce "ready" until a run starts, adopt the run id of the run's first episode start,
// and hand on each episode start and checkpoint request once, in order, until the run is over.
#pragma once
#include <chrono>
#include <functional>
#include <vector>

#include "uavcov/dds/convert.h"
#include "uavcov/training.h"

namespace uavcov::dds {

struct EpisodeStart {
  std::uint32_t episode = 0;
  EpisodeMode mode = EpisodeMode::Untrained;
  std::vector<Vec2> starts;
};

class RunFollower {
 public:
  RunFollower(fdds::DataReader* control, fdds::DataWriter* status, std::int16_t self, int agents)
      : control_(control), status_(status), self_(self), agents_(agents) {}

  // Announces readiness every 200 ms while no run has started and `matched` holds (every
  // writer of the caller has matched its readers).
  void announce(bool matched);
  // Takes the episode controls of the run; calls `on_start` for the next episode's start and
  // `on_checkpoint(learned)` for a checkpoint request. Rules: the run id is that of the first
  // start of episode 0 heard; controls of other runs are dropped; a start of an episode other
  // than the next one is a repeat (dropped); nothing after "run over" counts. Returns false
  // once the coordinator has ended the run. Throws DdsError on a malformed control.
  bool poll(const std::function<void(const EpisodeStart&)>& on_start,
            const std::function<void(std::uint64_t learned)>& on_checkpoint = {});

  std::uint64_t run() const { return run_; }
  std::uint32_t next_episode() const { return next_; }

 private:
  fdds::DataReader* control_;
  fdds::DataWriter* status_;
  std::int16_t self_;
  int agents_;
  std::uint64_t run_ = 0;
  std::uint32_t next_ = 0;
  bool over_ = false;
  std::chrono::steady_clock::time_point announced_{};
};

}  // namespace uavcov::dds
