// Injected faults in simulated time (docs/faults.md): what the world's link filter lets
// through, and when a UAV is lost or comes back. Every answer depends only on the scenario,
// its seed, the episode number and the tick, so a faulted run is reproduced bit for bit
// in-process and by the world process of a fleet, on one host or several.
//
// An exchange is what agent i receives about a neighbour j ∈ N_i (within r_c, (3.3)) on
// the link j -> i:
//   - at each of i's decisions: j's γ-map, current and next γ point (the request's view);
//   - at every tick: j's position, which the repulsion (3.4) of i uses.
// A lost exchange does not arrive: i decides as if j were out of range, or is not pushed
// away by j in that tick. A delayed exchange holds j's data as of `delay` seconds earlier:
// the map and γ points j had shared at the end of that tick, its position then. Losses are
// drawn per link, per decision (tick and round) or per tick, from the scenario seed
// (keyed_uniform over stream::kFaults): entry k of faults.links loses the exchange when its
// draw is below its `loss`; the delay of an exchange is the largest of the entries that
// cover it. A partition cuts every link between its groups. The conflict arbitration of
// §4.3 (world.h) still uses the true r_c links: two agents that chose the same point find
// out when they next hear each other.
#pragma once
#include <cstdint>
#include <vector>

#include "uavcov/scenario.h"

namespace uavcov {

enum class LossCause : std::uint8_t {
  Scripted = 1,  // faults.processes kill
  Died = 2,      // its process died (the launcher saw it, or its DDS participant lease lapsed)
  Silent = 3,    // it did not answer within network.deadline + 1 s
};
const char* loss_cause_name(LossCause c);

struct LostAgent {
  int agent = 0;
  int episode = 0;
  int tick = 0;
  LossCause cause = LossCause::Scripted;
};

class LinkFilter {
 public:
  LinkFilter(const Scenario& s);
  // Any link fault or partition at all (else every call below is trivially "delivered").
  bool active() const { return active_; }
  // The most ticks any exchange is delayed by.
  int max_delay_ticks() const { return max_delay_; }
  void begin_episode(int episode) { episode_ = episode; }

  struct Verdict {
    bool lost = false;
    int delay_ticks = 0;
  };
  enum class Kind : std::uint64_t { Decision = 1, Position = 2 };
  // The exchange j -> i at `tick` (and decision `round`; 0 for positions).
  Verdict exchange(Kind kind, int tick, int round, int from, int to) const;

 private:
  struct Entry {
    LinkFault f;
    int delay_ticks;
  };
  std::uint64_t seed_;
  double dt_;
  bool active_ = false;
  int max_delay_ = 0;
  int episode_ = 0;
  std::vector<Entry> links_;
  struct Cut {
    FaultWindow when;
    std::vector<int> group;  // per agent; agents in no group get a group of their own
  };
  std::vector<Cut> cuts_;
};

// The scripted process faults of one agent, by episode (faults.processes).
class ProcessSchedule {
 public:
  explicit ProcessSchedule(const Scenario& s);
  // The tick of `episode` at which agent i is killed, or -1.
  int kill_tick(int agent, int episode) const;
  // Whether agent i takes part in `episode` from its start: not killed in an earlier episode
  // unless restarted since, up to and including `episode`.
  bool alive_at_start(int agent, int episode) const;
  // Who takes part in `episode` from its start (empty if everyone does).
  std::vector<char> alive_mask(int agents, int episode) const;
  // Whether agent i comes back (a new process, an empty Q-table) at the start of `episode`.
  bool restarts_at(int agent, int episode) const;
  bool any_restart(int agent) const;
  // The stall of agent i in `episode`: from `tick` for `seconds` of wall time (seconds 0: none).
  struct Stall {
    int tick = -1;
    double seconds = 0;
  };
  Stall stall(int agent, int episode) const;
  // The episode at whose start the world (or coordinator) kills itself, or -1 ...
  int role_kill_episode(FaultRole role) const;
  // ... and the tick (0: before the episode starts).
  int role_kill_tick(FaultRole role) const;

 private:
  std::vector<ProcessFault> p_;
  double dt_;
};

}  // namespace uavcov
