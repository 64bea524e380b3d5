#include "uavcov/dds/follower.h"

#include <cmath>

namespace uavcov::dds {

void RunFollower::announce(bool matched) {
  const auto now = std::chrono::steady_clock::now();
  if (run_ != 0 || !matched || now - announced_ < std::chrono::milliseconds(200)) return;
  msg::AgentStatus ready;
  ready.header(stamp(0, 0, -1, self_));
  ready.kind(msg::STATUS_READY);
  status_->write(&ready);
  announced_ = now;
}

bool RunFollower::poll(const std::function<void(const EpisodeStart&)>& on_start,
                       const std::function<void(std::uint64_t)>& on_checkpoint) {
  drain<msg::EpisodeControl>(control_, [&](const msg::EpisodeControl& c) {
    const auto& h = c.header();
    if (run_ == 0 && c.command() == msg::CONTROL_START && h.episode() == 0 && h.run() != 0) run_ = h.run();
    if (run_ == 0 || h.run() != run_ || over_) return;  // another run, or before ours
    switch (c.command()) {
      case msg::CONTROL_RUN_OVER:
        over_ = true;
        return;
      case msg::CONTROL_CHECKPOINT:
        if (on_checkpoint) on_checkpoint(c.learned());
        return;
      case msg::CONTROL_START:
        break;
      default:
        throw DdsError("episode control from the coordinator: command " +
                       std::to_string(static_cast<std::uint32_t>(c.command())));
    }
    if (h.episode() != next_) return;  // a repeat
    if (static_cast<std::uint32_t>(c.mode()) > static_cast<std::uint32_t>(msg::MODE_GREEDY))
      throw DdsError("episode control from the coordinator: mode " + std::to_string(static_cast<std::uint32_t>(c.mode())));
    const auto& v = c.starts();
    if (static_cast<int>(v.size()) != 2 * agents_)
      throw DdsError("episode control from the coordinator: " + std::to_string(v.size()) + " start values for " +
                     std::to_string(agents_) + " agents");
    EpisodeStart e;
    e.episode = h.episode();
    e.mode = c.mode() == msg::MODE_UNTRAINED ? EpisodeMode::Untrained
             : c.mode() == msg::MODE_LEARNING ? EpisodeMode::Learning
                                              : EpisodeMode::Greedy;
    for (int i = 0; i < agents_; ++i) {
      const double x = v[2 * static_cast<std::size_t>(i)], y = v[2 * static_cast<std::size_t>(i) + 1];
      if (!std::isfinite(x) || !std::isfinite(y))
        throw DdsError("episode control from the coordinator: start of agent " + std::to_string(i) + " is not finite");
      e.starts.emplace_back(x, y);
    }
    ++next_;
    on_start(e);
  });
  return !over_;
}

}  // namespace uavcov::dds
