#include "uavcov/dds/follower.h"

#include "uavcov/dds/bus.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace uavcov::dds {
namespace {
int matched_count(fdds::DataWriter* w) { return matched(w); }
}  // namespace

Heartbeats::Heartbeats(Bus& bus, std::int16_t self, double deadline, const Members* members)
    : self_(self),
      deadline_(deadline),
      members_(members),
      since_(static_cast<std::uint64_t>(
          std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count())) {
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
    h.since(since_);
    send(writer_, h);
    sent_ = now;
  }
  drain_info<msg::Heartbeat>(reader_, [&](const msg::Heartbeat& h, const fdds::SampleInfo& info) {
    const Prefix from = prefix_of(info);
    if (h.header().sender() == kSenderWorld) {
      if (members_ && members_->bound(Members::world()) && !members_->is(Members::world(), from)) return;
      world_ = now;
      heard_world_ = true;
      world_run_ = h.header().run();
      world_episode_ = h.header().episode();
    } else if (h.header().sender() == kSenderCoordinator) {
      bool known = false;
      for (const auto& c : coordinators_) known = known || c.first == from;
      if (!known && coordinators_.size() < 16) coordinators_.emplace_back(from, h.since());
      if (members_ && members_->bound(Members::coordinator()) && !members_->is(Members::coordinator(), from)) return;
      coordinator_ = now;
      heard_coordinator_ = true;
    }
  });
}

bool Heartbeats::other_coordinator(const Prefix& self, Prefix& other) const {
  // Only one that started earlier (or at the same nanosecond with a smaller prefix) holds
  // the domain: of two coordinators started together, exactly one yields.
  for (const auto& [p, since] : coordinators_)
    if (p != self && (since < since_ || (since == since_ && p < self))) {
      other = p;
      return true;
    }
  return false;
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

namespace {
std::string host_name() {
  char buf[64] = {};
  ::gethostname(buf, sizeof buf - 1);
  return buf;
}
}  // namespace

RunFollower::RunFollower(fdds::DataReader* control, fdds::DataWriter* join, std::int16_t self, int agents,
                         const Prefix& me, Contract contract, Rejections& rejected)
    : control_(control), join_(join), self_(self), agents_(agents), me_(me), contract_(std::move(contract)),
      rejected_(rejected), members_(agents) {}

void RunFollower::announce(bool matched) {
  const auto now = std::chrono::steady_clock::now();
  if (flown_ || over_ || matched_count(join_) < 1 || now - announced_ < std::chrono::milliseconds(200)) return;
  msg::Join j;
  join_msg(contract_, self_, j);
  j.ready(matched);
  j.pid(static_cast<std::uint32_t>(::getpid()));
  j.host(host_name());
  send(join_, j);
  announced_ = now;
}

bool RunFollower::poll(const std::function<void(const EpisodeStart&)>& on_start,
                       const std::function<void(std::uint64_t)>& on_checkpoint) {
  const int my_slot = self_ < 0 ? Members::world() : Members::agent(self_);
  drain_info<msg::EpisodeControl>(control_, [&](const msg::EpisodeControl& c, const fdds::SampleInfo& info) {
    const auto& h = c.header();
    const Prefix from = prefix_of(info);
    const std::string who = "sender " + std::to_string(h.sender()) + " (participant " + show(from) + ")";
    if (run_ == 0) {
      // Not bound yet: the first start that binds this participant to its role.
      if (c.command() != msg::CONTROL_START || h.run() == 0) return;
      Members m(agents_);
      try {
        m.read(c.members());
      } catch (const DdsError& e) {
        rejected_.add("episode control", who, e.what());
        return;
      }
      if (!m.is(my_slot, me_) || !m.is(Members::coordinator(), from)) {
        // A run in which another participant flies as us: two processes claim this role.
        bool flies = self_ < 0;
        for (std::int16_t a : c.alive()) flies = flies || a == self_;
        if (m.bound(my_slot) && flies && m.is(Members::coordinator(), from))
          throw ContractError(std::string("two processes claim ") + (self_ < 0 ? "the world" : "agent " + std::to_string(self_)) +
                              ": run " + std::to_string(h.run()) + " flies participant " + show(m.at(my_slot)) +
                              ", not this one (" + show(me_) + ")");
        return;  // not our run (yet)
      }
      run_ = h.run();
      next_ = h.episode();
      coordinator_ = from;
    }
    if (from != coordinator_) {
      rejected_.add("episode control", who, "not the coordinator of this run");
      return;
    }
    if (h.run() != run_ || over_) return;  // another run of our coordinator, or after ours
    if (c.command() == msg::CONTROL_RUN_OVER) {
      over_ = true;
      return;
    }
    if (c.command() == msg::CONTROL_CHECKPOINT) {
      if (on_checkpoint) on_checkpoint(c.learned());
      return;
    }
    EpisodeStart e;
    try {
      if (c.command() != msg::CONTROL_START) throw DdsError("command " + std::to_string(static_cast<std::uint32_t>(c.command())));
      if (h.episode() < next_) return;  // a repeat
      if (static_cast<std::uint32_t>(c.mode()) > static_cast<std::uint32_t>(msg::MODE_GREEDY))
        throw DdsError("mode " + std::to_string(static_cast<std::uint32_t>(c.mode())));
      const auto& v = c.starts();
      if (static_cast<int>(v.size()) != 2 * agents_)
        throw DdsError(std::to_string(v.size()) + " start values for " + std::to_string(agents_) + " agents");
      e.episode = h.episode();
      e.process_faults = c.process_faults();
      if (c.learned() > kMaxLearnedEpisodes)
        throw DdsError("learned " + std::to_string(c.learned()) + " learning episodes, above " +
                       std::to_string(kMaxLearnedEpisodes));
      e.learned = c.learned();
      e.alive.assign(static_cast<std::size_t>(agents_), 0);
      for (std::int16_t a : c.alive()) {
        if (a < 0 || a >= agents_) throw DdsError("alive agent " + std::to_string(a) + " does not exist");
        e.alive[static_cast<std::size_t>(a)] = 1;
      }
      for (int i = 0; i < agents_; ++i) {
        const double x = v[2 * static_cast<std::size_t>(i)], y = v[2 * static_cast<std::size_t>(i) + 1];
        if (!std::isfinite(x) || !std::isfinite(y)) throw DdsError("start of agent " + std::to_string(i) + " is not finite");
        e.starts.emplace_back(x, y);
      }
      Members m(agents_);
      m.read(c.members());
      if (!m.is(my_slot, me_) || !m.is(Members::coordinator(), coordinator_))
        throw DdsError("members table that does not bind this process or its coordinator");
      members_ = m;
      e.mode = c.mode() == msg::MODE_UNTRAINED ? EpisodeMode::Untrained
               : c.mode() == msg::MODE_LEARNING ? EpisodeMode::Learning
                                                : EpisodeMode::Greedy;
      next_ = h.episode() + 1;
    } catch (const DdsError& err) {
      rejected_.add("episode control", who, err.what());
      return;
    }
    on_start(e);  // outside the try: what the episode throws is not the control's fault
    // A restarted agent's new process is bound by the first start after its first join, ready
    // or not, and flies once the coordinator has heard it ready: it announces until then.
    if (self_ < 0 || e.takes_part(self_)) flown_ = true;
  });
  return !over_;
}

}  // namespace uavcov::dds
