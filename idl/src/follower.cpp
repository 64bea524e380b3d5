#include "uavcov/dds/follower.h"

namespace uavcov::dds {

void RunFollower::announce(bool matched) {
  const auto now = std::chrono::steady_clock::now();
  if (run_ != 0 || !matched || now - announced_ < std::chrono::milliseconds(200)) return;
  msg::AgentStatus ready;
  ready.header(stamp(0, kReadyEpisode, -1, self_));
  status_->write(&ready);
  announced_ = now;
}

bool RunFollower::poll(const std::function<void(const EpisodeStart&)>& on_start) {
  bool over = false;
  drain<msg::EpisodeControl>(control_, [&](const msg::EpisodeControl& c) {
    const auto& h = c.header();
    if (run_ == 0 && c.command() == 1 && h.episode() == 0) run_ = h.run();
    if (run_ == 0 || h.run() != run_ || over) return;  // another run, or before ours
    if (c.command() == 2) {
      over = true;
      return;
    }
    if (c.command() != 1) throw DdsError("episode control: command " + std::to_string(c.command()));
    if (h.episode() != next_) return;  // a repeat
    if (c.mode() > 2) throw DdsError("episode control: mode " + std::to_string(c.mode()));
    const auto& v = c.starts();
    if (static_cast<int>(v.size()) != 2 * agents_)
      throw DdsError("episode control: " + std::to_string(v.size()) + " start values for " + std::to_string(agents_) +
                     " agents");
    EpisodeStart e;
    e.episode = h.episode();
    e.mode = static_cast<EpisodeMode>(c.mode());
    for (int i = 0; i < agents_; ++i)
      e.starts.emplace_back(v[2 * static_cast<std::size_t>(i)], v[2 * static_cast<std::size_t>(i) + 1]);
    ++next_;
    on_start(e);
  });
  return !over;
}

}  // namespace uavcov::dds
