#include "uavcov/dds/follower.h"

#include <cmath>
#include <cstdio>

namespace uavcov::dds {

Heartbeats::Heartbeats(Bus& bus, std::int16_t self, double deadline) : self_(self), deadline_(deadline) {
  if (self == kSenderWorld || self == kSenderCoordinator)
    writer_ = bus.writer(kTopicHeartbeat, fdds::TypeSupport(new msg::HeartbeatPubSubType()));
  reader_ = bus.reader(kTopicHeartbeat, fdds::TypeSupport(new msg::HeartbeatPubSubType()), nullptr);
}

void Heartbeats::beat(std::uint64_t run, std::uint32_t episode, std::int32_t tick) {
  const auto now = std::chrono::steady_clock::now();
  // This process itself was stalled (a scripted stall, a stopped process): it gives the
  // others a fresh deadline instead of blaming them for its own silence.
  if (called_ != std::chrono::steady_clock::time_point{} && now - called_ > std::chrono::seconds(1)) {
    if (heard_world_) world_ = now;
    if (heard_coordinator_) coordinator_ = now;
  }
  called_ = now;
  if (writer_ && now - sent_ >= std::chrono::milliseconds(250)) {
    msg::Heartbeat h;
    h.header(stamp(run, episode, tick, self_));
    writer_->write(&h);
    sent_ = now;
  }
  drain<msg::Heartbeat>(reader_, [&](const msg::Heartbeat& h) {
    if (h.header().sender() == kSenderWorld) {
      world_ = now;
      heard_world_ = true;
    } else if (h.header().sender() == kSenderCoordinator) {
      coordinator_ = now;
      heard_coordinator_ = true;
    }
  });
}

bool Heartbeats::heard(std::int16_t sender) const {
  return sender == kSenderWorld ? heard_world_ : sender == kSenderCoordinator && heard_coordinator_;
}

void Heartbeats::check(std::int16_t sender, const std::string& doing) {
  if (!heard(sender)) return;
  const auto last = sender == kSenderWorld ? world_ : coordinator_;
  const double age = std::chrono::duration<double>(std::chrono::steady_clock::now() - last).count();
  if (age <= stale_after(deadline_)) return;
  const std::string who = sender == kSenderWorld ? "world" : "coordinator";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.1f", age);
  throw PeerSilent("no heartbeat from the " + who + " for " + buf + " s (network.deadline + 2 s) while " + doing, who);
}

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
  auto named = [&](const msg::EpisodeControl& c) {
    if (self_ < 0) return true;  // the world takes part in every episode
    for (std::int16_t a : c.alive())
      if (a == self_) return true;
    return false;
  };
  drain<msg::EpisodeControl>(control_, [&](const msg::EpisodeControl& c) {
    const auto& h = c.header();
    if (run_ == 0 && c.command() == msg::CONTROL_START && h.run() != 0 && named(c)) {
      run_ = h.run();
      next_ = h.episode();
    }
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
    if (h.episode() < next_) return;  // a repeat
    if (static_cast<std::uint32_t>(c.mode()) > static_cast<std::uint32_t>(msg::MODE_GREEDY))
      throw DdsError("episode control from the coordinator: mode " + std::to_string(static_cast<std::uint32_t>(c.mode())));
    const auto& v = c.starts();
    if (static_cast<int>(v.size()) != 2 * agents_)
      throw DdsError("episode control from the coordinator: " + std::to_string(v.size()) + " start values for " +
                     std::to_string(agents_) + " agents");
    EpisodeStart e;
    e.episode = h.episode();
    e.process_faults = c.process_faults();
    e.alive.assign(static_cast<std::size_t>(agents_), 0);
    for (std::int16_t a : c.alive()) {
      if (a < 0 || a >= agents_)
        throw DdsError("episode control from the coordinator: alive agent " + std::to_string(a) + " does not exist");
      e.alive[static_cast<std::size_t>(a)] = 1;
    }
    e.mode = c.mode() == msg::MODE_UNTRAINED ? EpisodeMode::Untrained
             : c.mode() == msg::MODE_LEARNING ? EpisodeMode::Learning
                                              : EpisodeMode::Greedy;
    for (int i = 0; i < agents_; ++i) {
      const double x = v[2 * static_cast<std::size_t>(i)], y = v[2 * static_cast<std::size_t>(i) + 1];
      if (!std::isfinite(x) || !std::isfinite(y))
        throw DdsError("episode control from the coordinator: start of agent " + std::to_string(i) + " is not finite");
      e.starts.emplace_back(x, y);
    }
    next_ = h.episode() + 1;
    on_start(e);
  });
  return !over_;
}

}  // namespace uavcov::dds
