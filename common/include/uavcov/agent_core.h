// One UAV's side of a run, whatever carries its messages: the in-process fleet (LocalFleet)
// and the agent process over DDS (agent/) drive this very class, so the order below is
// written once and the two cannot drift apart.
//
// Per episode:
//   start():   the deferred updates of the episode before are applied (every agent has
//              learned from it by now: in-process all of them, over DDS the coordinator has
//              every agent's status before it starts the next), then the mode's policy flies:
//              the untrained policy (Untrained) or the learner, exploring and updating
//              (Learning) or greedy and read-only (Greedy); its Brain starts on the γ point
//              closest to the agent's start (docs/readings.md, reading 15).
//   decide():  before each decision the learner applies its deferred updates of the
//              episode's earlier ticks; MC-Q's updates of this very tick stay deferred until
//              the tick is over (a neighbour asking at this tick must not see them, and a
//              conflict re-plan later in the tick redoes them), MI-Q defers nothing.
//   learn():   R(T) (4.7) at the end of an episode the agent flew to its end; the terminal
//              updates stay deferred: a neighbour's own terminal update may still ask this
//              agent's table as it was before them (McqLearner::xi_at).
//   settle():  applies every deferred update: once every agent has learned (the next start,
//              a checkpoint, the in-process fleet at the episode's end).
//
// Keep-best (training.keep_best, not in the thesis): after a learning episode whose T is
// shorter than that of every learning episode this learner learned from before, settle()
// copies its table (all updates applied) as the best snapshot. A GreedyBest episode flies
// the greedy policy on that snapshot; the next start puts the learner's own table back. Every
// agent knows T from the reward, so the agents of a fleet snapshot after the same episodes
// without a word between them. A fresh learner (set_learner: a scripted restart, a new agent
// process, a resumed run) starts without a snapshot; until it has one, GreedyBest flies its
// current table.
#pragma once
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "uavcov/decision.h"
#include "uavcov/learners.h"

namespace uavcov {

class AgentCore {
 public:
  // `untrained`: the policy of untrained episodes (make_untrained_policy).
  AgentCore(const Grid& g, int id, std::unique_ptr<Policy> untrained);
  AgentCore(const Grid& g, int id, std::unique_ptr<Policy> untrained, std::unique_ptr<Learner> learner)
      : AgentCore(g, id, std::move(untrained)) {
    set_learner(std::move(learner));
  }
  AgentCore(const AgentCore&) = delete;
  AgentCore& operator=(const AgentCore&) = delete;

  int id() const { return id_; }
  // The learner of learning and greedy episodes; replaces the one installed before (a
  // scripted restart brings a fresh one). Null: the agent does not learn (sweep).
  void set_learner(std::unique_ptr<Learner> l);
  Learner* learner() const { return learner_; }
  // The learner as MC-Q (null for MI-Q, sweep or none): the one that asks its neighbours.
  McqLearner* mcq() const { return mcq_; }

  // Start of the run's episode `episode` in `mode` (throws std::logic_error for a learning
  // or greedy episode without a learner): every agent's start position and who takes part.
  void start(int episode, EpisodeMode mode, const std::vector<Vec2>& starts, const std::vector<char>& alive);
  EpisodeMode mode() const { return mode_; }
  // One decision of the episode started last.
  Decision decide(const DecisionRequest& r);
  // Whether a decision waits on other agents' answers (MC-Q learning asks its neighbours for
  // their ξ): a DDS agent then decides on its main thread, not on the thread that delivers them.
  bool asks_peers() const { return mcq_ != nullptr && flying_ == learning_.get() && learner_->training(); }
  // The agent's γ-map after its last decision (what it shares).
  const CellSet& map() const { return flying_->map(); }
  // The policy flying this episode (the untrained one before any start).
  Policy& policy() { return flying_->policy(); }
  Brain& brain() { return *flying_; }

  // The end of an episode it flew: learns from R(T) (a learning episode), given T, the ticks
  // simulated and its neighbours at the last tick, and counts it.
  void learn(double R, double T, int ticks, const std::vector<int>& neighbours);
  // Applies every deferred update (see above).
  void settle();
  // Keep a best snapshot (above); off by default.
  void set_keep_best(bool on) { keep_best_ = on; }
  // T of the learning episode the best snapshot was taken after (infinity: none yet).
  double best_T() const { return best_T_; }
  bool has_best() const { return best_ != nullptr; }
  // The learning episodes of the run behind the learner's table: set where a run's count is
  // known (an agent process takes it from the coordinator when it first flies), and one more
  // after each learning episode learned from.
  std::uint64_t learned() const { return learned_; }
  void set_learned(std::uint64_t n) { learned_ = n; }
  // Q-table size and checksum with every deferred update applied, without applying them.
  std::size_t entries() const;
  std::uint64_t checksum() const;

 private:
  const Grid* grid_;
  int id_;
  Brain untrained_;
  std::unique_ptr<Brain> learning_;
  Learner* learner_ = nullptr;
  McqLearner* mcq_ = nullptr;
  Brain* flying_;
  EpisodeMode mode_ = EpisodeMode::Untrained;
  std::uint64_t learned_ = 0;
  bool keep_best_ = false;
  bool snapshot_due_ = false;
  bool flying_best_ = false;  // best_ holds the learner's own table, the learner the snapshot
  double best_T_;
  std::unique_ptr<QTable> best_;
};

}  // namespace uavcov
