// The world: physics for all UAVs, the r_c link filter, reach detection, conflict
// arbitration, the global coverage record and the end of the episode. It owns simulated
// time, a tick count. It holds no agent's brain: it tells agents when they must decide and
// what each may hear, and takes their decisions back. The in-process engine and the world
// process of the distributed runtime both drive this class through the same phases.
//
// One tick t, with positions p(t) and velocities v(t) (docs/model.md, "Tick semantics"):
//   1. sense():      N_i(t) = {j != i : ||p_j - p_i|| <= r_c} (3.3); every moving agent with
//                    ||p_i - γ(next_i)|| < ε (4.5) reaches its next γ point: the global
//                    coverage count of that point goes up and it becomes its current point.
//                    If every γ point has now been covered the episode ends, T = t dt.
//   2. decisions, in rounds: round 0 asks every agent that reached its point; each agent
//      decides from what was shared at the end of the previous round (maps and next γ points
//      of its neighbours), so decisions in one round do not depend on each other's order.
//      arbitrate() then commits the round and looks for neighbours (within r_c at tick t)
//      with the same next γ point: the one that keeps it is the hovering one, else the one
//      closer to it (decision.conflict_rule = closer; ties and lower_id: the lower id); the
//      other re-plans in the next round. Rounds repeat until no conflict is left.
//   3. integrate():  u = u^α + u^γ from p(t), v(t) for all agents at once, then (3.2).
//
// Injected faults (faults.h): the link filter decides, per exchange, whether a neighbour's
// view reaches a decision and whether its position reaches the repulsion, and how late; a
// lost UAV (a scripted kill at the start of its tick's sense(), or a process that died or
// went silent, through lose()) leaves the physics, the neighbour sets and the link filter,
// its target is free, and with faults.lost_cells = recover the γ cells only it knew are
// uncovered again.
#pragma once
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "uavcov/decision.h"
#include "uavcov/faults.h"
#include "uavcov/grid.h"
#include "uavcov/motion.h"
#include "uavcov/safety.h"
#include "uavcov/scenario.h"

namespace uavcov {

struct Visit {
  int tick = 0;
  Cell cell;
  int earlier_coverings = 0;  // how often any agent had covered the point before (k_r)
};

struct DecisionTask {
  int agent = 0;
  DecisionRequest request;  // its neighbour views stay valid until the next arbitrate()
};

class World {
 public:
  World(const Scenario& s, const Grid& g);

  // Tick 0 of episode `episode`: positions at `starts`, zero velocities, each agent's current
  // and next γ point the one closest to its start (initial action 1). `alive[i] == 0`: agent
  // i does not take part (lost earlier; empty: everyone does).
  void reset(const std::vector<Vec2>& starts, int episode = 0, const std::vector<char>& alive = {});

  void sense();
  bool covered() const { return covered_cells_ == grid_.cells(); }
  bool timed_out() const { return time() > timeout_; }
  // Agent i is lost now (its process died or went silent): out of the physics, the links and
  // this tick's decisions.
  void lose(int agent, LossCause cause);
  bool alive(int i) const { return alive_[static_cast<std::size_t>(i)] != 0; }
  const std::vector<char>& alive_mask() const { return alive_; }
  int living() const { return living_; }
  const std::vector<LostAgent>& lost() const { return lost_; }
  // The agents this tick's sense() removed by a scripted kill.
  const std::vector<int>& killed_now() const { return killed_now_; }
  // Exchanges the link filter lost or delayed in this episode: decision views, and
  // positions for the repulsion.
  long lost_exchanges() const { return lost_exchanges_; }
  long delayed_exchanges() const { return delayed_exchanges_; }
  long lost_positions() const { return lost_positions_; }
  long delayed_positions() const { return delayed_positions_; }
  // The agents that reached their next γ point in this tick's sense().
  const std::vector<int>& reached() const { return reached_; }

  // Round 0 of the tick's decisions: one task per agent that reached its γ point.
  const std::vector<DecisionTask>& decision_tasks();
  // An agent's answer to its task, with its map after the decision (as it shares it).
  void submit(int agent, const Decision& d, const CellSet& map);
  // Commits the round; returns the re-plan tasks of conflict losers (empty: settled).
  const std::vector<DecisionTask>& arbitrate();

  void integrate();

  // sense() measures every pair of a fleet of at most this many; a larger one through
  // buckets (the same result).
  static constexpr int kAllPairsUpTo = 48;

  int tick() const { return tick_; }
  int episode() const { return episode_; }
  double time() const { return tick_ * dt_; }
  double timeout() const { return timeout_; }
  int agents() const { return n_; }
  const std::vector<Vec2>& positions() const { return p_; }
  const std::vector<Vec2>& velocities() const { return v_; }
  Cell current(int i) const { return current_[i]; }
  Cell next(int i) const { return next_[i]; }
  bool hovering(int i) const { return hovering_[i] != 0; }
  const std::vector<int>& neighbours(int i) const { return nbr_[i]; }
  int coverings(Cell c) const { return coverings_[grid_.index(c)]; }
  int covered_cells() const { return covered_cells_; }
  const std::vector<Visit>& visits(int i) const { return visits_[i]; }
  // Minimum pairwise distance over all ticks sensed so far (infinity for one agent).
  double min_separation() const { return min_sep_; }
  int min_separation_tick() const { return min_sep_tick_; }
  // Ticks at which some pair of agents was closer than record.near_miss.
  int near_miss_ticks() const { return near_miss_ticks_; }
  // A hash of the whole trajectory so far: every tick's positions, velocities and next γ
  // points, bit for bit.
  std::uint64_t hash() const { return hash_; }
  // False once a position or velocity stopped being a finite number (a diverging motion
  // model): the episode cannot be reported.
  bool finite() const { return finite_; }
  int decisions() const { return decisions_; }
  int conflicts() const { return conflicts_; }
  int unresolved_conflicts() const { return unresolved_; }
  // The link filter's verdict on the position exchange from -> to at this tick (faults.h):
  // what an observer draws for the link (delivered without a link fault).
  LinkFilter::Verdict position_link(int from, int to) const {
    return filter_.active() ? filter_.exchange(LinkFilter::Kind::Position, tick_, 0, from, to) : LinkFilter::Verdict{};
  }

 private:
  DecisionTask make_task(int agent, DecisionReason why);
  // j's shared state (γ points, map) at the end of tick `tick` (delayed exchanges).
  struct Version {
    int tick;
    Cell current, next;
    CellSet map;
  };
  const Version& version_at(int j, int tick) const;
  void record_version(int j);
  void recount_coverage();
  // A multiply-rotate mix: order-sensitive, cheap enough for every tick, and the same on
  // every host. It detects any difference in the trajectory; it is no cryptographic hash.
  void mix(std::uint64_t v) {
    const std::uint64_t x = (hash_ ^ v) * 0x9E3779B97F4A7C15ULL;
    hash_ = (x << 27) | (x >> 37);
  }

  const Grid& grid_;
  Motion motion_;
  std::optional<SafetyFilter> safety_;  // safety.enabled
  int n_;
  double dt_, eps2_, rc2_, timeout_;
  ConflictRule rule_;
  double near2_;

  int tick_ = 0;
  int round_ = 0;
  std::vector<Vec2> p_, v_, u_, w_;  // w_: next velocities, for the safety layer
  std::vector<Cell> current_, next_, last_reached_;
  std::vector<int> arrival_coverings_;
  std::vector<char> hovering_;
  std::vector<std::vector<int>> nbr_;
  std::vector<int> coverings_;
  int covered_cells_ = 0;
  std::vector<int> reached_;
  std::vector<std::vector<Visit>> visits_;

  // What each agent shared at the end of the last committed round, and this round's answers.
  std::vector<CellSet> shared_map_, staged_map_;
  std::vector<Cell> staged_next_;
  std::vector<char> staged_hover_, staged_;
  std::vector<std::vector<NeighbourView>> views_;
  std::vector<DecisionTask> tasks_;
  std::vector<char> loser_;
  std::vector<std::vector<int>> prev_nbr_;              // nbr_ of the last sense(): new links
  std::vector<std::pair<std::uint64_t, int>> bucket_;  // sense(): (bucket, agent), sorted
  bool new_links_ = false;

  double min_sep_ = 0;
  int min_sep_tick_ = 0;
  int near_miss_ticks_ = 0;
  std::uint64_t hash_ = 0;
  bool finite_ = true;
  int decisions_ = 0, conflicts_ = 0, unresolved_ = 0;

  // Faults.
  const Scenario* s_;
  LinkFilter filter_;
  ProcessSchedule schedule_;
  bool recover_cells_;
  bool has_kills_;
  int episode_ = 0;
  std::vector<char> alive_;
  int living_ = 0;
  std::vector<int> kill_at_;  // this episode's scripted kill tick per agent, -1: none
  std::vector<int> killed_now_;
  std::vector<LostAgent> lost_;
  std::vector<std::deque<Version>> versions_;  // only with delayed exchanges
  std::vector<std::vector<Vec2>> p_hist_;      // positions of the last max_delay + 1 ticks
  long lost_exchanges_ = 0, delayed_exchanges_ = 0, lost_positions_ = 0, delayed_positions_ = 0;
};

}  // namespace uavcov
