// The learners of chapter 5: MC-Q (§5.1, Algorithms 1-4) and MI-Q (§5.2, Algorithms 5-7).
// Each is one agent's Policy: it sees only that agent's decisions (its fused map, its
// neighbours' γ points), the reward signal the world attaches to a decision, R(T) from the
// coordinator and, for MC-Q, what its neighbours answer about their own experience.
#pragma once
#include <cstdint>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "uavcov/decision.h"
#include "uavcov/qtable.h"
#include "uavcov/rng.h"
#include "uavcov/scenario.h"

namespace uavcov {

// When an MC-Q update asks: the learner's episode count and the tick (kEndTick for the
// episode's terminal update). A neighbour answers from its table with every update made
// before that moment applied and none made at it or later — what the in-process engine's
// per-tick commit gives, whatever the order or timing of the processes.
struct XiWhen {
  std::uint32_t episode = 0;
  std::int32_t tick = 0;
  friend bool operator<(XiWhen a, XiWhen b) { return a.episode != b.episode ? a.episode < b.episode : a.tick < b.tick; }
};
constexpr std::int32_t kEndTick = 0x7fffffff;

// How an MC-Q learner reaches its neighbours' experience for (5.2).
class PeerTables {
 public:
  virtual ~PeerTables() = default;
  // ξ_j(s, a) of neighbour j, from j's table as of `when` and j's own record (mpg) of where
  // (s, a) led it, if j has experienced (s, a); false otherwise.
  virtual bool xi(int neighbour, XiWhen when, const std::uint64_t* key, int action, double reward,
                  double& out) const = 0;
  // All neighbours at once: experienced[k] and out[k] for neighbours[k]. The default asks
  // one after the other; over DDS all questions go out before the first answer is awaited.
  virtual void xi_all(const int* neighbours, int count, XiWhen when, const std::uint64_t* key, int action,
                      double reward, std::vector<char>& experienced, std::vector<double>& out) const {
    experienced.assign(static_cast<std::size_t>(count), 0);
    out.assign(static_cast<std::size_t>(count), 0.0);
    for (int k = 0; k < count; ++k)
      experienced[static_cast<std::size_t>(k)] = xi(neighbours[k], when, key, action, reward, out[static_cast<std::size_t>(k)]);
  }
};

// Peers asked all at once (over DDS: every question out before the first answer is awaited):
// one neighbour's ξ is xi_all() of one.
class PeersAllAtOnce : public PeerTables {
 public:
  bool xi(int neighbour, XiWhen when, const std::uint64_t* key, int action, double reward, double& out) const override {
    std::vector<char> seen;
    std::vector<double> values;
    xi_all(&neighbour, 1, when, key, action, reward, seen, values);
    out = values[0];
    return seen[0] != 0;
  }
  void xi_all(const int* neighbours, int count, XiWhen when, const std::uint64_t* key, int action, double reward,
              std::vector<char>& experienced, std::vector<double>& out) const override = 0;
};

class Learner : public Policy {
 public:
  Learner(const Scenario& s, const Grid& g, int agent);
  // Training: explore (MI-Q) and update. Otherwise greedy, read-only (the "trained" test).
  void set_training(bool on) { training_ = on; }
  bool training() const { return training_; }
  int agent() const { return agent_; }
  QTable& table() { return table_; }
  const QTable& table() const { return table_; }
  const StateKeyBuilder& keys() const { return keys_; }
  // Exchanges the table with `other` (AgentCore's best snapshot), between episodes.
  virtual void swap_table(QTable& other) { std::swap(table_, other); }

 protected:
  // The greedy choice (5.5) among `candidates` on the row of `key` (all zero if absent).
  int greedy(const std::uint64_t* key, ActionSet candidates) const;
  virtual double value(std::int32_t row, int action) const { return table_.row(row).at(action); }

  const Scenario* s_;
  int agent_;
  TieBreak tie_;
  StateKeyBuilder keys_;
  QTable table_;
  bool training_ = true;
  std::vector<std::uint64_t> key_;  // scratch
};

class McqLearner : public Learner {
 public:
  McqLearner(const Scenario& s, const Grid& g, int agent);
  void set_peers(const PeerTables* peers) { peers_ = peers; }
  void swap_table(QTable& other) override;

  void reset_episode(int episode) override;
  int select(const DecisionContext& ctx) override;
  void observe(const DecisionContext& ctx, const Decision& d) override;
  void commit() override;
  void end_episode(const EpisodeEnd& e) override;

  // ξ_i(s, a) = Q(s, a) + α [r + γ max_{A^p} Q(s', ·) - Q(s, a)] (5.1) on this agent's
  // committed table, for a neighbour asking about (s, a); false if never experienced.
  bool xi_committed(const std::uint64_t* key, int action, double reward, double& out) const;
  // The same as of `when`: first applies the deferred updates made before it. Safe to call
  // from another thread (the DDS answer thread) while this learner decides.
  bool xi_at(XiWhen when, const std::uint64_t* key, int action, double reward, double& out);
  // Applies the deferred updates made before `when`.
  void commit_before(XiWhen when);
  // Applies the deferred updates of this episode's earlier ticks (an agent process, before it
  // decides at `tick`): those of `tick` itself stay deferred, as in-process until the tick's
  // end, because a conflict re-plan later in the tick may redo them.
  void commit_before_tick(std::int32_t tick);
  // The table checksum with every deferred update applied (without applying them).
  std::uint64_t checksum_with_pending() const;
  // Whether Algorithm 3's back-propagation is on (r_c < mcq.backprop_below_rc).
  bool back_propagates() const { return backprop_; }

  struct Tuple {
    std::int32_t s;            // row of s
    int a;
    double r;
    std::int32_t next;         // row of s', or kTerminal
    std::uint16_t next_allowed;  // A^p at s'
    std::uint16_t allowed;     // the actions s offered at the decision
  };
  const std::vector<Tuple>& memory() const { return memory_; }

 private:
  struct Write {
    std::int32_t row;
    int a;
    double q;
    std::int32_t next;
    std::uint16_t next_allowed;
    XiWhen when;
  };
  double value(std::int32_t row, int action) const override;
  // How an update treats Q(s, a) before it: Plain reads it; Record also keeps it in prior_
  // (the update of a completed tuple, which a conflict re-plan may redo); Redo reads it from
  // prior_, i.e. the redone update replaces the first one as if that had never been made.
  enum class Pass : std::uint8_t { Plain, Record, Redo };
  // (5.1) + (5.2) for memory_[k]; the result is deferred until commit().
  void update(std::size_t k, const int* neighbours, int count, Pass pass = Pass::Plain);
  // Algorithm 3: re-update the tuples before k, newest first, until one whose state offered
  // more than one action has been updated.
  void back_propagate(std::size_t k, const int* neighbours, int count, Pass pass = Pass::Plain);
  // The update of memory_[k] (Algorithm 3 too when its reward is negative).
  void update_completed(std::size_t k, const int* neighbours, int count, Pass pass);

  void apply(const Write& w);
  const PeerTables* peers_ = nullptr;
  bool backprop_;
  XiWhen now_{0, 0};  // the run episode (reset_episode) and the current tick
  mutable std::mutex mu_;       // table_ and writes_, for xi_at from another thread
  bool in_flight_ = false;
  Tuple flight_{};
  // The row's allowed bits before the decision in flight added its A': restored when a
  // conflict re-plan discards that decision.
  std::uint16_t flight_row_allowed_ = 0;
  // memory_.back()'s s' and A^p are the decision in flight's state and A': when a conflict
  // re-plan discards that decision, the tuple is pointed at the re-plan and updated again.
  bool linked_ = false;
  struct Prior {
    std::int32_t row;
    int a;
    double q;
  };
  std::vector<Prior> prior_;  // Q before the linked tuple's update (and its Algorithm 3 chain)
  std::vector<Tuple> memory_;
  std::vector<Write> writes_;
  std::vector<int> nb_ids_;
  std::vector<char> xi_seen_;
  std::vector<double> xi_values_;
};

// (5.11) with docs/readings.md 18's sign: P_e = P_stop + (P_start - P_stop) e^{-λ_d t}, t the
// simulated ticks of the whole training so far. The one place it is computed.
double miq_exploration(const MiqConfig& c, double training_ticks);

class MiqLearner : public Learner {
 public:
  MiqLearner(const Scenario& s, const Grid& g, int agent, std::uint64_t run_seed);

  void reset_episode(int episode) override;
  int select(const DecisionContext& ctx) override;
  void observe(const DecisionContext& ctx, const Decision& d) override;
  void end_episode(const EpisodeEnd& e) override;

  // miq_exploration at the ticks trained before this episode plus `tick_in_episode`.
  double exploration(int tick_in_episode) const;
  std::uint64_t training_ticks() const { return ticks_; }
  // This episode's (row, action) pairs that (5.10) will credit with R(T).
  const std::vector<std::pair<std::int32_t, int>>& memory() const { return memory_; }
  void set_training_ticks(std::uint64_t t) { ticks_ = t; }
  Rng& rng() { return rng_; }
  // (5.10) with the row renewal rule, for one (s, a): Q <- max(Q, R); when R is a new
  // maximum and another action of the row already holds R, that entry is cleared to 0.
  static void episodic_update(QRow& row, int a, double R);

 private:
  Rng rng_;
  std::uint64_t ticks_ = 0;
  bool in_flight_ = false;  // memory_.back() is the decision in flight
  std::vector<std::pair<std::int32_t, int>> memory_;
};

// The in-process PeerTables: the other learners' tables as of the asker's moment, read
// directly (McqLearner::xi_at), as an agent process answers its neighbours over DDS.
class InProcessPeers : public PeerTables {
 public:
  explicit InProcessPeers(std::vector<McqLearner*> all) : all_(std::move(all)) {}
  bool xi(int neighbour, XiWhen when, const std::uint64_t* key, int action, double reward, double& out) const override {
    return all_[static_cast<std::size_t>(neighbour)]->xi_at(when, key, action, reward, out);
  }

 private:
  std::vector<McqLearner*> all_;
};

}  // namespace uavcov
