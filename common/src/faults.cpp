#include "uavcov/faults.h"

#include <algorithm>
#include <cmath>

#include "uavcov/rng.h"

namespace uavcov {

const char* loss_cause_name(LossCause c) {
  switch (c) {
    case LossCause::Scripted: return "scripted";
    case LossCause::Died: return "died";
    case LossCause::Silent: return "silent";
  }
  return "?";
}

namespace {
int ticks_of(double seconds, double dt) { return static_cast<int>(std::llround(seconds / dt)); }
}  // namespace

LinkFilter::LinkFilter(const Scenario& s) : seed_(s.seed), dt_(s.motion.dt) {
  for (const LinkFault& f : s.faults.links) {
    links_.push_back(Entry{f, ticks_of(f.delay, dt_)});
    max_delay_ = std::max(max_delay_, links_.back().delay_ticks);
  }
  for (const PartitionFault& p : s.faults.partitions) {
    Cut c{p.when, std::vector<int>(static_cast<std::size_t>(s.agents.count), -1)};
    for (std::size_t g = 0; g < p.groups.size(); ++g)
      for (int a : p.groups[g]) c.group[static_cast<std::size_t>(a)] = static_cast<int>(g);
    int next = static_cast<int>(p.groups.size());
    for (int& g : c.group)
      if (g < 0) g = next++;
    cuts_.push_back(std::move(c));
  }
  active_ = !links_.empty() || !cuts_.empty();
}

LinkFilter::Verdict LinkFilter::exchange(Kind kind, int tick, int round, int from, int to) const {
  Verdict v;
  const double t = tick * dt_;
  for (const Cut& c : cuts_)
    if (c.when.covers(episode_, t) && c.group[static_cast<std::size_t>(from)] != c.group[static_cast<std::size_t>(to)]) {
      v.lost = true;
      return v;
    }
  for (std::size_t k = 0; k < links_.size(); ++k) {
    const LinkFault& f = links_[k].f;
    if ((f.from >= 0 && f.from != from) || (f.to >= 0 && f.to != to) || !f.when.covers(episode_, t)) continue;
    if (f.loss > 0) {
      const std::uint64_t where = (static_cast<std::uint64_t>(from) << 32) | static_cast<std::uint32_t>(to);
      const std::uint64_t when = (static_cast<std::uint64_t>(static_cast<std::uint32_t>(tick)) << 16) |
                                 (static_cast<std::uint64_t>(round) & 0xffff);
      const double u = keyed_uniform(derive_seed(seed_, stream::kFaults, static_cast<std::uint64_t>(episode_)),
                                     static_cast<std::uint64_t>(kind), when, where, k);
      if (u < f.loss) {
        v.lost = true;
        return v;
      }
    }
    v.delay_ticks = std::max(v.delay_ticks, links_[k].delay_ticks);
  }
  return v;
}

ProcessSchedule::ProcessSchedule(const Scenario& s) : p_(s.faults.processes), dt_(s.motion.dt) {}

int ProcessSchedule::kill_tick(int agent, int episode) const {
  int tick = -1;
  for (const ProcessFault& f : p_)
    if (f.role == FaultRole::Agent && f.agent == agent && f.kind == ProcessFaultKind::Kill && f.episode == episode) {
      const int k = ticks_of(f.time, dt_);
      tick = tick < 0 ? k : std::min(tick, k);
    }
  return tick;
}

bool ProcessSchedule::alive_at_start(int agent, int episode) const {
  // The latest of this agent's kills before `episode` and restarts up to it decides.
  int last_kill = -1, last_restart = -1;
  for (const ProcessFault& f : p_) {
    if (f.role != FaultRole::Agent || f.agent != agent) continue;
    if (f.kind == ProcessFaultKind::Kill && f.episode < episode) last_kill = std::max(last_kill, f.episode);
    if (f.kind == ProcessFaultKind::Restart && f.episode <= episode) last_restart = std::max(last_restart, f.episode);
  }
  return last_kill < 0 || last_restart > last_kill;
}

std::vector<char> ProcessSchedule::alive_mask(int agents, int episode) const {
  std::vector<char> m(static_cast<std::size_t>(agents), 1);
  bool all = true;
  for (int i = 0; i < agents; ++i) {
    m[static_cast<std::size_t>(i)] = alive_at_start(i, episode) ? 1 : 0;
    all = all && m[static_cast<std::size_t>(i)];
  }
  if (all) m.clear();
  return m;
}

bool ProcessSchedule::restarts_at(int agent, int episode) const {
  for (const ProcessFault& f : p_)
    if (f.role == FaultRole::Agent && f.agent == agent && f.kind == ProcessFaultKind::Restart && f.episode == episode)
      return true;
  return false;
}

bool ProcessSchedule::any_restart(int agent) const {
  for (const ProcessFault& f : p_)
    if (f.role == FaultRole::Agent && f.agent == agent && f.kind == ProcessFaultKind::Restart) return true;
  return false;
}

ProcessSchedule::Stall ProcessSchedule::stall(int agent, int episode) const {
  Stall st;
  for (const ProcessFault& f : p_)
    if (f.role == FaultRole::Agent && f.agent == agent && f.kind == ProcessFaultKind::Stall && f.episode == episode) {
      st.tick = ticks_of(f.time, dt_);
      st.seconds = f.seconds;
    }
  return st;
}

int ProcessSchedule::role_kill_episode(FaultRole role) const {
  for (const ProcessFault& f : p_)
    if (f.role == role && f.kind == ProcessFaultKind::Kill) return f.episode;
  return -1;
}

int ProcessSchedule::role_kill_tick(FaultRole role) const {
  for (const ProcessFault& f : p_)
    if (f.role == role && f.kind == ProcessFaultKind::Kill) return ticks_of(f.time, dt_);
  return -1;
}

}  // namespace uavcov
