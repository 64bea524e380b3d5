// One agent's decision-maker (§5.1 action selection, Algorithms 2 and 6).
//
// A Brain is the whole of what one UAV knows and decides: its own γ-information map, its
// current and next γ points, and a Policy for case 1. It sees the world only through a
// DecisionRequest: its own position, and for each neighbour j in N_i (within r_c, as the
// link filter lets through) j's current and next γ points and j's map as j last shared it.
// The in-process engine and the agent process of the distributed runtime run this very
// class, one object per agent.
#pragma once
#include <array>
#include <memory>
#include <vector>

#include "uavcov/actions.h"
#include "uavcov/grid.h"
#include "uavcov/scenario.h"

namespace uavcov {

// What agent i hears about one neighbour j ∈ N_i.
struct NeighbourView {
  int id = -1;
  Cell current;                 // p_j^γ, j's current γ point (state (4.1))
  Cell next;                    // j's next γ point (excluded by (5.3), (5.4), (5.8))
  const CellSet* map = nullptr; // j's γ-information map as last shared
};

enum class DecisionReason : std::uint8_t {
  Reached = 1,   // the agent reached its next γ point this tick (4.5)
  Conflict = 2,  // a neighbour has the same next γ point and keeps it (§4.3 conflict cases)
};

struct DecisionRequest {
  int tick = 0;
  int round = 0;  // 0 for reach decisions, 1.. for conflict re-plans within the tick
  DecisionReason reason = DecisionReason::Reached;
  Vec2 position = Vec2::Zero();  // own continuous position p_i at the tick
  const NeighbourView* neighbours = nullptr;
  int neighbour_count = 0;
  // The environment's reward signal for (4.6) (docs/readings.md 20): how often, by any agent, the
  // γ point that action a leads to from the agent's current point has been covered, indexed
  // by a = 1..9; -1 outside the grid. Learners use it; the untrained policies ignore it.
  std::array<int, 10> coverings{};
  // Reached only: how often the point just reached had been covered, by anyone, before this
  // arrival (k_r of (4.6) when the reward is taken on arrival); -1 otherwise.
  int arrival_coverings = -1;
  // alive[j] != 0 for every agent alive at this tick (the world's word on losses, as a ground
  // station would announce them); null: everyone. Only a planner (the sweep baseline) uses it.
  const std::vector<char>* alive = nullptr;
};

enum class DecisionCase : std::uint8_t {
  Restricted = 1,  // case 1: A'_i non-empty, the policy chooses (5.5)
  Nearest = 2,     // case 2: towards the nearest unvisited, unallocated γ point (5.6)-(5.8)
  Hover = 3,       // case 3: S^γ_i empty, a' = 1 (5.9); the agent stays for the episode
  Planned = 4,     // a planner's step along its own plan (the sweep baseline, not the thesis)
};

struct Decision {
  int action = 1;
  Cell target;               // the next γ point
  DecisionCase kase = DecisionCase::Restricted;
  ActionSet restricted;      // A'_i at the decision (empty in cases 2 and 3)
  // Set by a fleet whose agent died or went silent instead of answering (faults.h).
  bool lost = false;
  std::uint8_t lost_cause = 0;  // a LossCause
};

// Everything the case-1 policy may use: the agent's state (4.1) and A'_i.
struct DecisionContext {
  int agent = 0;
  int tick = 0;
  DecisionReason reason = DecisionReason::Reached;
  Cell current;                      // own p_i^γ
  Vec2 position = Vec2::Zero();      // own continuous position p_i (DecisionRequest::position)
  const CellSet* map = nullptr;      // own fused map M_i
  const NeighbourView* neighbours = nullptr;
  int neighbour_count = 0;
  ActionSet restricted;              // A'_i (5.3), never empty when a policy is asked
  const std::array<int, 10>* coverings = nullptr;  // DecisionRequest::coverings
  int arrival_coverings = -1;                      // DecisionRequest::arrival_coverings
};

// Chooses among equally good actions (docs/readings.md 16).
int pick_tied(ActionSet candidates, TieBreak rule);

// What an agent is told when an episode ends: the coordinator's R(T) (4.7) and who its
// neighbours were at the last tick.
struct EpisodeEnd {
  double R = 0;        // episodic reward; 0 for an episode stopped by the time-out
  double T = 0;        // s
  int ticks = 0;       // ticks the episode simulated
  const int* neighbours = nullptr;
  int neighbour_count = 0;
};

class Policy {
 public:
  virtual ~Policy() = default;
  // The start of the run's episode `episode` (the number every process of a fleet shares).
  virtual void reset_episode(int episode) { (void)episode; }
  // Also at the start of an episode: every agent's start position and who takes part (what
  // the coordinator's episode start tells every process). Only a planner uses it.
  virtual void reset_team(const std::vector<Vec2>& starts, const std::vector<char>& alive) {
    (void)starts;
    (void)alive;
  }
  // A planner makes every decision itself, instead of the thesis' three cases: Brain::decide
  // then asks plan() (after its map update) and takes its action; kase is Planned or Hover.
  virtual bool plans() const { return false; }
  virtual Decision plan(const DecisionContext& ctx, const DecisionRequest& req) {
    (void)ctx;
    (void)req;
    return {};
  }
  // Case 1: choose from ctx.restricted.
  virtual int select(const DecisionContext& ctx) = 0;
  // Told of every decision, all three cases, after it is made (learners record it).
  virtual void observe(const DecisionContext& ctx, const Decision& d) { (void)ctx; (void)d; }
  // End of the tick's decisions: learners apply the updates they deferred (so that what a
  // neighbour reads during a tick never depends on the order agents were asked in).
  virtual void commit() {}
  virtual void end_episode(const EpisodeEnd& e) { (void)e; }
};

// Which policy flies an episode.
enum class EpisodeMode : std::uint8_t {
  Untrained = 0,  // the untrained policies (all-zero Q-tables, no exploration)
  Learning = 1,   // the learners explore and update
  Greedy = 2,     // the learners' greedy policy, no exploration, no updates (the trained test)
  GreedyBest = 3, // the same on each learner's best snapshot (training.keep_best; AgentCore)
};
// "untrained", "learning", "greedy", "greedy-best" (results, recordings, logs).
const char* mode_name(EpisodeMode m);

// Sweep and Route: the classical baselines of sweep.h and route.h (no learning; not part of
// the thesis).
enum class Algorithm { Mcq, Miq, Sweep, Route };
const char* algorithm_name(Algorithm a);
Algorithm parse_algorithm(const std::string& name);  // "mcq" | "miq" | "sweep" | "route", throws ScenarioError
// Whether the algorithm learns (train, curve and checkpoints exist for it).
inline bool learns(Algorithm a) { return a == Algorithm::Mcq || a == Algorithm::Miq; }
// parse_algorithm, refusing an algorithm that does not learn: `what` names the command.
Algorithm parse_learning_algorithm(const std::string& name, const std::string& what);

// Untrained MC-Q (Algorithm 2 on an all-zero Q-table): argmax over A'_i ties everywhere, so
// the tie-break alone decides.
class UntrainedMcqPolicy : public Policy {
 public:
  explicit UntrainedMcqPolicy(TieBreak t) : tie_(t) {}
  int select(const DecisionContext& ctx) override;

 private:
  TieBreak tie_;
};

// Untrained MI-Q (Algorithm 6 with no exploration on an all-zero Q-table): horizontal and
// vertical actions of A'_i first, diagonal ones only when none is left, then the tie-break.
class UntrainedMiqPolicy : public Policy {
 public:
  explicit UntrainedMiqPolicy(TieBreak t) : tie_(t) {}
  int select(const DecisionContext& ctx) override;

 private:
  TieBreak tie_;
};

// The policy of an agent that does not learn: the untrained MC-Q or MI-Q policy, or one of the
// planners (the route planner prices its routes with `motion`, which it then needs).
std::unique_ptr<Policy> make_untrained_policy(Algorithm a, TieBreak t, const Grid& g, int agent,
                                              const MotionConfig* motion = nullptr);

// (5.3) A'_i: in-grid actions whose target is uncovered in `map` and is no neighbour's next
// γ point.
ActionSet restricted_actions(const Grid& g, Cell current, const CellSet& map, const NeighbourView* nb, int count);
// (5.4) whether S^γ_i is non-empty, and (5.6) its point nearest to `position` (ties: the
// lowest cell index). Returns kNoCell when S^γ_i is empty.
Cell nearest_unallocated(const Grid& g, const CellSet& map, const NeighbourView* nb, int count, const Vec2& position);
// A planner's decision (sweep.h, route.h): one adjacent step towards `goal`, never onto a
// neighbour's next γ point; with no goal (kNoCell: its own path done), towards the nearest
// uncovered, unallocated γ point it knows of (as case 2); with its map full, it hovers.
Decision planned_step(const Grid& g, const DecisionContext& ctx, const DecisionRequest& req, Cell goal);
// (5.7)-(5.8): the in-grid action, whose target is no neighbour's next γ point, closest to
// `goal` (squared distance of γ points in metres; ties: the lowest action number).
int step_towards(const Grid& g, Cell current, Cell goal, const NeighbourView* nb, int count);

class Brain {
 public:
  Brain(const Grid& g, int id, std::unique_ptr<Policy> policy);

  // Start of the run's episode `episode`: an empty map, the initial γ point closest to the
  // start position, initial action 1 (docs/readings.md 15).
  // `starts` and `alive` (empty: everyone) go to the policy's reset_team.
  void reset(Cell initial, int episode = 0, const std::vector<Vec2>& starts = {}, const std::vector<char>& alive = {});
  Decision decide(const DecisionRequest& req);
  // decide() in two halves, for a caller that chooses case 1's action itself (the Python
  // environment, tools/python): begin() does everything up to the choice and returns the
  // context when case 1 asks for one (valid, with `req`, until finish()), else null;
  // finish(action) completes the decision, with `action` in case 1 (throws
  // std::invalid_argument naming it when it is not in A'_i) and ignoring it otherwise.
  const DecisionContext* begin(const DecisionRequest& req);
  Decision finish(int action);

  int id() const { return id_; }
  const CellSet& map() const { return map_; }
  Cell current() const { return current_; }
  Cell next() const { return next_; }
  bool hovering() const { return hovering_; }
  Policy& policy() { return *policy_; }

 private:
  const Grid* grid_;
  int id_;
  std::unique_ptr<Policy> policy_;
  CellSet map_;
  Cell current_;
  Cell next_;
  bool hovering_ = false;
  DecisionContext ctx_;  // of the decision begun
  Decision pending_;
  bool choosing_ = false;  // begin() returned the context: case 1 waits for finish(action)
};

}  // namespace uavcov
