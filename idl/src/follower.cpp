#include "uavcov/dds/follower.h"

#include "uavcov/dds/bus.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace uavcov::dds {
Heartbeats::Heartbeats(Bus& bus, Admission& admission, std::int16_t self, double deadline)
    // Polled from the main loops, never a wake-up of their own: a heartbeat is only looked at
    // for its age.
    : inbox_(bus, -1, admission, Bind::Known, nullptr, false),
      self_(self),
      deadline_(deadline),
      since_(static_cast<std::uint64_t>(
          std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count())) {
  if (self == kSenderWorld || self == kSenderCoordinator) writer_ = Writer<TopicId::Heartbeat>(bus);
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
    writer_.send(h);
    sent_ = now;
  }
  // The admission takes only the bound world's and coordinator's, once they are bound; until
  // then every coordinator heard is noted (a second one on the domain: a run is on it; the
  // coordinator binds itself only when its run starts).
  inbox_.take([&](const msg::Heartbeat& h, const From& from) {
    if (h.header().sender() == kSenderWorld) {
      world_ = now;
      heard_world_ = true;
      world_run_ = h.header().run();
      world_episode_ = h.header().episode();
    } else {
      bool known = false;
      for (const auto& c : coordinators_) known = known || c.first == from.participant;
      if (!known && coordinators_.size() < 16) coordinators_.emplace_back(from.participant, h.since());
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

RunFollower::RunFollower(Bus& bus, Admission& admission, std::int16_t self, Contract contract)
    : admission_(admission), control_(bus, -1, admission), join_(bus, self), self_(self), agents_(admission.agents()),
      me_(bus.prefix()), contract_(std::move(contract)), members_(admission.agents()) {}

void RunFollower::need(MatchList& m) const {
  m.need(join_.get(), 1, "coordinator");
  m.need(control_.get(), 1, "coordinator");
}

void RunFollower::announce(bool matched) {
  const auto now = std::chrono::steady_clock::now();
  if (flown_ || over_ || join_.matched() < 1 || now - announced_ < std::chrono::milliseconds(200)) return;
  msg::Join j;
  join_msg(contract_, self_, j);
  j.ready(matched);
  j.pid(static_cast<std::uint32_t>(::getpid()));
  j.host(host_name());
  join_.send(j);
  announced_ = now;
}

bool RunFollower::poll(const std::function<void(const EpisodeStart&)>& on_start,
                       const std::function<void(std::uint64_t)>& on_checkpoint) {
  const int my_slot = self_ < 0 ? Members::world() : Members::agent(self_);
  struct Event {
    bool start;
    EpisodeStart e;
    std::uint64_t learned;
  };
  std::vector<Event> events;  // in the order they came
  control_.take([&](const msg::EpisodeControl& c, const From& from) {
    const auto& h = c.header();
    if (admission_.run() == 0) {
      // Not bound yet. A coordinator that refuses the fleet this process joined names it: it
      // ends, as for bad input (the coordinator said why).
      if (c.command() == msg::CONTROL_REFUSED) {
        const auto& p = c.participants();
        for (std::size_t k = 0; k + 12 <= p.size(); k += 12)
          if (std::equal(me_.begin(), me_.end(), p.begin() + static_cast<std::ptrdiff_t>(k)))
            throw ContractError("the coordinator (participant " + show(from.participant) + ") refused the fleet: " +
                                c.reason().to_string());
        return;
      }
      // The first start that binds this participant to its role.
      if (c.command() != msg::CONTROL_START || h.run() == 0) return;
      Members m(agents_);
      m.read(c.members());  // a table of the wrong size: refused
      if (!m.is(my_slot, me_) || !m.is(Members::coordinator(), from.participant)) {
        // A run in which another participant flies as us: two processes claim this role.
        bool flies = self_ < 0;
        for (std::int16_t a : c.alive()) flies = flies || a == self_;
        if (m.bound(my_slot) && flies && m.is(Members::coordinator(), from.participant))
          throw ContractError(std::string("two processes claim ") + (self_ < 0 ? "the world" : "agent " + std::to_string(self_)) +
                              ": run " + std::to_string(h.run()) + " flies participant " + show(m.at(my_slot)) +
                              ", not this one (" + show(me_) + ")");
        under_way_ = true;
        return;  // not our run (yet)
      }
      next_ = h.episode();
      members_ = m;
      admission_.set_members(m);
      admission_.set_run(h.run());
    }
    if (over_) return;  // nothing after the run's end
    if (c.command() == msg::CONTROL_RUN_OVER) {
      over_ = true;
      return;
    }
    if (c.command() == msg::CONTROL_CHECKPOINT) {
      events.push_back({false, {}, c.learned()});
      return;
    }
    if (c.command() != msg::CONTROL_START) throw BadSample("command " + std::to_string(static_cast<std::uint32_t>(c.command())));
    if (h.episode() < next_) return;  // a repeat
    EpisodeStart e = start_of(c, agents_);
    Members m(agents_);
    m.read(c.members());
    if (!m.is(my_slot, me_) || !m.is(Members::coordinator(), from.participant))
      throw BadSample("members table that does not bind this process or its coordinator");
    members_ = m;
    admission_.set_members(m);
    next_ = h.episode() + 1;
    events.push_back({true, std::move(e), 0});
  });
  // Outside the admission: what an episode throws is not the control's fault.
  for (const Event& ev : events) {
    if (!ev.start) {
      if (on_checkpoint) on_checkpoint(ev.learned);
      continue;
    }
    on_start(ev.e);
    // A restarted agent's new process is bound by the first start after its first join, ready
    // or not, and flies once the coordinator has heard it ready: it announces until then.
    if (self_ < 0 || ev.e.takes_part(self_)) flown_ = true;
  }
  return !over_;
}

}  // namespace uavcov::dds
