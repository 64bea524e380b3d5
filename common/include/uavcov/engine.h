// The in-process episode engine: one World and one Brain per agent, driven through the
// World's tick phases (world.h). Runs until the fused global map is full or T > N T_min.
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <memory>
#include <stdexcept>
#include <vector>

#include "uavcov/agent_core.h"
#include "uavcov/decision.h"
#include "uavcov/grid.h"
#include "uavcov/network.h"
#include "uavcov/scenario.h"
#include "uavcov/world.h"

namespace uavcov {

// An episode that cannot be reported: the motion model produced a position that is not a
// finite number. what() names the tick and the agent.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct EpisodeResult;

// What an observer of an episode sees (a recording of an in-process run, replay --check):
// the same moments at which the world process writes its samples, so that an in-process
// recording and a fleet's can be compared message by message (docs/recording.md).
class EpisodeObserver {
 public:
  virtual ~EpisodeObserver() = default;
  // The episode starts: world.tick() is 0, positions are the starts.
  virtual void begin(const World& w, EpisodeMode mode) = 0;
  // A scripted kill removed `agent` at the start of this tick.
  virtual void killed(int agent, const World& w) = 0;
  // One decision round: the tasks and, for task k, the decision and the map shared after it.
  virtual void round(const std::vector<DecisionTask>& tasks, const std::vector<Decision>& decisions,
                     const std::vector<const CellSet*>& maps) = 0;
  // The tick's state once its decisions settled (before its motion step), for every tick of
  // the episode, the last one included.
  virtual void tick(const World& w) = 0;
  // The episode is over and every agent has learned from it.
  virtual void finished(const EpisodeResult& r, const World& w) = 0;
};

struct EpisodeOptions {
  int episode = 0;             // the run's episode number (faults.h: which faults apply)
  // Which policies fly (AgentCore::start). Unset: the learners where a Team installed them,
  // learning or greedy as the team was set (Team::set_training), else the untrained ones.
  std::optional<EpisodeMode> mode;
  std::vector<char> alive;     // agents taking part (empty: all); see ProcessSchedule
  bool trajectory = false;     // record every tick's positions and next γ points
  bool coverage_curve = false; // record the fine-grid covered area per tick (Fig. 6.2)
  bool network = false;        // record the communication graph's metrics per tick (network.h)
  // Called every tick after the decisions settled, before the motion step (tests, tools).
  std::function<void(const World&)> on_tick;
  EpisodeObserver* observer = nullptr;  // unset: the engine's (Engine::set_observer)
};

struct AgentResult {
  Vec2 start = Vec2::Zero();
  std::vector<Visit> visits;  // the γ points it reached, in order
};

struct EpisodeResult {
  double T = 0;              // s: time of the tick at which the fused map became full (+ init_time)
  bool covered = false;      // false: stopped by the time-out T > N T_min
  int ticks = 0;             // ticks simulated (the last one included)
  double T_min = 0;          // (4.9)
  double R = 0;              // R(T) (4.7) given to every agent; 0 after a time-out
  double min_separation = 0; // m, over all ticks and pairs
  int min_separation_tick = 0;
  int near_miss_ticks = 0;   // ticks with a pair closer than record.near_miss
  std::uint64_t hash = 0;    // trajectory hash (World::hash) mixed with T and coverage
  int decisions = 0, conflicts = 0, unresolved_conflicts = 0;
  int rounds = 0;            // decision rounds: the world's synchronisation points with agents
  int repeat_visits = 0;     // reaches of already covered γ points
  int diagonal_moves = 0;    // decisions taking a diagonal action
  int episode = 0;           // the run's episode number
  // Injected faults (faults.h): the UAVs lost in this episode, and the exchanges the link
  // filter lost or delayed (decision views; positions for the repulsion).
  std::vector<LostAgent> lost_agents;
  std::vector<char> alive_at_end;  // who was alive when the episode ended (empty: everyone)
  long lost_exchanges = 0, delayed_exchanges = 0, lost_positions = 0, delayed_positions = 0;
  std::vector<AgentResult> agents;
  // Optional records, one entry per tick 0..ticks-1.
  std::vector<Vec2> positions;        // ticks x N, row-major
  std::vector<Cell> targets;          // ticks x N
  std::vector<double> covered_area;   // m^2 covered by the sensing discs up to each tick
  struct NetworkTick {
    GraphMetrics graph;
    int lost_links = 0, delayed_links = 0;  // links within r_c whose position exchange the link filter lost / delayed
    int living = 0;
  };
  std::vector<NetworkTick> network;   // with EpisodeOptions::network
};

// The covered-area curve of Figure 6.2: the area is cut into small squares of side f, and a
// square counts as covered once its centre lies within r_s of some agent.
class CoverageRecorder {
 public:
  CoverageRecorder(double width, double height, double fine_cell, double sensing_radius);
  void reset();
  void add(const Vec2& p);
  int covered() const { return covered_; }
  int squares() const { return rows_ * cols_; }
  double covered_area() const { return covered_ * f_ * f_; }

 private:
  double w_, h_, f_, r_;
  int rows_, cols_, words_;
  std::vector<std::uint64_t> bits_;
  int covered_ = 0;
};

// How the world reaches the agents' brains: directly in one process (LocalFleet), or over
// DDS (the world process). run_episode drives either through the same calls.
class Fleet {
 public:
  virtual ~Fleet() = default;
  // Episode start: agent i starts on w.current(i).
  virtual void start(const World& w) = 0;
  // One round's tasks; for task k, decisions[k] and the map the agent shares after it
  // (valid until the next call). A fleet that loses an agent while waiting sets
  // decisions[k].lost (and maps[k] may be null): the world then loses it.
  virtual void decide(const std::vector<DecisionTask>& tasks, std::vector<Decision>& decisions,
                      std::vector<const CellSet*>& maps) = 0;
  // The tick's decisions are settled.
  virtual void end_tick() = 0;
  // A scripted kill removed agent i at the start of this tick (a fleet tells its process).
  virtual void killed(int agent, const World& w) { (void)agent; (void)w; }
  // The episode is over: R(T) (in r.R) reaches every agent with its final neighbours.
  virtual void finish(const EpisodeResult& r, const World& w) = 0;
};

// The in-process fleet: every agent's AgentCore, called in turn.
class LocalFleet : public Fleet {
 public:
  LocalFleet(std::vector<std::unique_ptr<AgentCore>>& agents, EpisodeMode mode) : agents_(&agents), mode_(mode) {}
  void start(const World& w) override;
  void decide(const std::vector<DecisionTask>& tasks, std::vector<Decision>& decisions,
              std::vector<const CellSet*>& maps) override;
  void end_tick() override {}
  void finish(const EpisodeResult& r, const World& w) override;

 private:
  std::vector<std::unique_ptr<AgentCore>>* agents_;
  EpisodeMode mode_;
};

// One episode: the world's tick loop (world.h) with the agents behind `fleet`. Throws
// SimulationError if the motion model diverges (never reports a NaN position or T).
EpisodeResult run_episode(const Scenario& s, const Grid& g, World& world, Fleet& fleet,
                          const std::vector<Vec2>& starts, const EpisodeOptions& opt = {});

class Engine {
 public:
  Engine(const Scenario& s, Algorithm algo);

  EpisodeResult run(const std::vector<Vec2>& starts, const EpisodeOptions& opt = {});

  const Scenario& scenario() const { return scenario_; }
  const Grid& grid() const { return grid_; }
  // Agent i's learner, for learning and greedy episodes (a Team installs them).
  void set_learner(int i, std::unique_ptr<Learner> l) { agents_[static_cast<std::size_t>(i)]->set_learner(std::move(l)); }
  AgentCore& agent(int i) { return *agents_[static_cast<std::size_t>(i)]; }
  // The policy that flies agent i when no mode is given: its learner if it has one, else its
  // untrained policy.
  Policy& policy(int i);
  // Watches every episode run() runs without an observer of its own (null: none).
  void set_observer(EpisodeObserver* o) { observer_ = o; }
  EpisodeObserver* observer() const { return observer_; }

 private:
  EpisodeObserver* observer_ = nullptr;
  Scenario scenario_;
  Grid grid_;
  World world_;
  std::vector<std::unique_ptr<AgentCore>> agents_;
};

}  // namespace uavcov
