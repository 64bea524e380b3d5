#include "uavcov/learners.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "uavcov/reward.h"

namespace uavcov {

// ------------------------------------------------------------------------------ Learner
Learner::Learner(const Scenario& s, const Grid& g, int agent)
    : s_(&s), agent_(agent), tie_(s.decision.tie_break), keys_(g, s.agents.count), table_(keys_.words()),
      key_(static_cast<std::size_t>(keys_.words())) {}

int Learner::greedy(const std::uint64_t* key, ActionSet candidates) const {
  const std::int32_t row = table_.find(key);
  if (row < 0) return pick_tied(candidates, tie_);
  double best = -std::numeric_limits<double>::infinity();
  for (int a = 1; a <= kActions; ++a)
    if (candidates.has(a)) best = std::max(best, value(row, a));
  ActionSet ties;
  for (int a = 1; a <= kActions; ++a)
    if (candidates.has(a) && value(row, a) == best) ties.add(a);
  return pick_tied(ties, tie_);
}

// --------------------------------------------------------------------------------- MC-Q
namespace {
// (5.1): ξ = Q(s, a) + α [r + γ max_{A^p} Q(s', ·) - Q(s, a)], given that max as next_max.
double xi_5_1(const McqConfig& c, double q, double r, double next_max) {
  return q + c.alpha * (r + c.gamma * next_max - q);
}
}  // namespace

McqLearner::McqLearner(const Scenario& s, const Grid& g, int agent)
    : Learner(s, g, agent), backprop_(s.comm_radius < s.mcq.backprop_below_rc) {}

void McqLearner::reset_episode(int episode) {
  std::lock_guard<std::mutex> lock(mu_);
  for (const Write& w : writes_) apply(w);  // the previous episode's terminal updates
  writes_.clear();
  in_flight_ = false;
  linked_ = false;
  prior_.clear();
  memory_.clear();
  // XiWhen's episode is the run's episode number, which every agent of a fleet shares (a
  // restarted agent's learner included).
  now_.episode = static_cast<std::uint32_t>(episode);
  now_.tick = 0;
}

double McqLearner::value(std::int32_t row, int action) const {
  // This tick's deferred writes first (newest wins), then the committed table.
  for (auto it = writes_.rbegin(); it != writes_.rend(); ++it)
    if (it->row == row && it->a == action) return it->q;
  return table_.row(row).at(action);
}

int McqLearner::select(const DecisionContext& ctx) {
  std::lock_guard<std::mutex> lock(mu_);
  keys_.build(ctx, key_.data());
  return greedy(key_.data(), ctx.restricted);  // (5.5): no random exploration in MC-Q
}

void McqLearner::swap_table(QTable& other) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!writes_.empty()) throw std::logic_error("MC-Q table swapped with deferred updates pending");
  std::swap(table_, other);
}

bool McqLearner::xi_at(XiWhen when, const std::uint64_t* key, int action, double reward, double& out) {
  commit_before(when);
  std::lock_guard<std::mutex> lock(mu_);
  return xi_committed(key, action, reward, out);
}

void McqLearner::apply(const Write& w) {
  QRow& r = table_.row(w.row);
  r.at(w.a) = w.q;
  r.next[w.a - 1] = w.next;
  r.next_allowed[w.a - 1] = w.next_allowed;
  r.experienced |= static_cast<std::uint16_t>(1U << w.a);
}

void McqLearner::commit_before(XiWhen when) {
  std::lock_guard<std::mutex> lock(mu_);
  std::size_t keep = 0;
  for (std::size_t k = 0; k < writes_.size(); ++k) {
    if (writes_[k].when < when)
      apply(writes_[k]);
    else
      writes_[keep++] = writes_[k];
  }
  writes_.resize(keep);
}

void McqLearner::commit_before_tick(std::int32_t tick) { commit_before(XiWhen{now_.episode, tick}); }

std::uint64_t McqLearner::checksum_with_pending() const {
  std::lock_guard<std::mutex> lock(mu_);
  QTable copy = table_;
  for (const Write& w : writes_) {
    QRow& r = copy.row(w.row);
    r.at(w.a) = w.q;
  }
  return table_checksum(copy);
}

bool McqLearner::xi_committed(const std::uint64_t* key, int action, double reward, double& out) const {
  const std::int32_t r = table_.find(key);
  if (r < 0) return false;
  const QRow& row = table_.row(r);
  if (!ActionSet(row.experienced).has(action)) return false;
  const std::int32_t n = row.next[action - 1];
  const double next_max = n == kTerminal ? 0.0 : max_q(table_.row(n), ActionSet(row.next_allowed[action - 1]));
  const double q = row.at(action);
  out = xi_5_1(s_->mcq, q, reward, next_max);
  return true;
}

void McqLearner::update(std::size_t k, const int* neighbours, int count, Pass pass) {
  const Tuple t = memory_[k];
  double xi_i;
  std::vector<std::uint64_t> key;
  {
    std::lock_guard<std::mutex> lock(mu_);
    const double next_max = t.next == kTerminal ? 0.0 : [&] {
      double m = -std::numeric_limits<double>::infinity();
      const ActionSet ap(t.next_allowed);
      if (ap.empty()) return 0.0;
      for (int a = 1; a <= kActions; ++a)
        if (ap.has(a)) m = std::max(m, value(t.next, a));
      return m;
    }();
    double q = value(t.s, t.a);
    if (pass == Pass::Record) {
      prior_.push_back(Prior{t.s, t.a, q});
    } else if (pass == Pass::Redo) {
      for (const Prior& p : prior_)  // the first record of (s, a): its value before the chain
        if (p.row == t.s && p.a == t.a) {
          q = p.q;
          break;
        }
    }
    xi_i = xi_5_1(s_->mcq, q, t.r, next_max);
    key.assign(table_.key(t.s), table_.key(t.s) + table_.key_words());
  }
  double sum = 0;  // asked without the lock: a neighbour's answer may need ours meanwhile
  if (peers_ != nullptr && count > 0) {
    peers_->xi_all(neighbours, count, now_, key.data(), t.a, t.r, xi_seen_, xi_values_);
    for (int j = 0; j < count; ++j)
      if (xi_seen_[static_cast<std::size_t>(j)]) sum += xi_values_[static_cast<std::size_t>(j)];  // only who experienced (s, a)
  }
  std::lock_guard<std::mutex> lock(mu_);
  writes_.push_back(Write{t.s, t.a, s_->mcq.w * xi_i + s_->mcq.w * sum, t.next, t.next_allowed, now_});  // (5.2)
}

void McqLearner::back_propagate(std::size_t k, const int* neighbours, int count, Pass pass) {
  for (std::size_t i = k; i-- > 0;) {
    update(i, neighbours, count, pass);
    if (ActionSet(memory_[i].allowed).size() > 1) break;
  }
}

void McqLearner::update_completed(std::size_t k, const int* neighbours, int count, Pass pass) {
  update(k, neighbours, count, pass);
  if (backprop_ && memory_[k].r < 0) back_propagate(k, neighbours, count, pass);
}

void McqLearner::observe(const DecisionContext& ctx, const Decision& d) {
  if (!training_) return;
  now_.tick = ctx.tick;
  nb_ids_.clear();
  for (int j = 0; j < ctx.neighbour_count; ++j) nb_ids_.push_back(ctx.neighbours[j].id);
  const int nb_count = static_cast<int>(nb_ids_.size());
  // A conflict re-plan discards the decision in flight: its target was never reached (its
  // A' was computed before the winner's choice was known). Nothing of it may stay.
  const bool replan = ctx.reason == DecisionReason::Conflict && in_flight_;

  // The state s' reached: its row (none in case 3) and A^p, the actions possible there.
  std::int32_t row = kTerminal;
  ActionSet possible;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (replan) table_.row(flight_.s).allowed = flight_row_allowed_;  // the discarded A' is not the row's
    if (d.kase != DecisionCase::Hover) {
      keys_.build(ctx, key_.data());
      row = table_.insert(key_.data());
      possible = d.kase == DecisionCase::Restricted ? d.restricted : ActionSet(static_cast<std::uint16_t>(1U << d.action));
      flight_row_allowed_ = table_.row(row).allowed;
      table_.row(row).allowed |= possible.bits();
    }
  }
  if (ctx.reason == DecisionReason::Reached && in_flight_) {
    // The decision in flight is complete: (s, a, r, s') into the memory, then (5.1)-(5.2).
    Tuple t = flight_;
    if (s_->reward.timing == RewardTiming::Arrival) t.r = step_reward(s_->reward, t.a, ctx.arrival_coverings);
    t.next = row;
    t.next_allowed = possible.bits();
    memory_.push_back(t);
    prior_.clear();
    update_completed(memory_.size() - 1, nb_ids_.data(), nb_count, Pass::Record);
    linked_ = true;
  } else if (replan && linked_) {
    // The tuple completed with the discarded decision's state: its s' is the re-planned
    // state and A^p the re-plan's A' (the action that lost is not among them), and its
    // update is made again in this tick, deferred and tagged like every other.
    Tuple& t = memory_.back();
    t.next = row;
    t.next_allowed = possible.bits();
    update_completed(memory_.size() - 1, nb_ids_.data(), nb_count, Pass::Redo);
  } else if (ctx.reason == DecisionReason::Reached) {
    linked_ = false;  // the episode's first reach: no tuple before it
  }
  in_flight_ = d.kase != DecisionCase::Hover;
  if (!in_flight_) linked_ = false;  // case 3: the tuple's s' is terminal, nothing follows it
  if (in_flight_) {
    const int covered_before = (*ctx.coverings)[static_cast<std::size_t>(d.action)];
    flight_ = Tuple{row, d.action, step_reward(s_->reward, d.action, covered_before), kTerminal, 0, possible.bits()};
  }
}

void McqLearner::commit() {
  std::lock_guard<std::mutex> lock(mu_);
  for (const Write& w : writes_) apply(w);
  writes_.clear();
}

void McqLearner::end_episode(const EpisodeEnd& e) {
  if (!training_) return;
  now_.tick = kEndTick;
  // The terminal tuple gets R(T) (the fourth case of (4.6)): the decision in flight, or, for
  // an agent that has been hovering, its last decision with a row.
  if (in_flight_) {
    Tuple t = flight_;
    t.r = e.R;
    t.next = kTerminal;
    t.next_allowed = 0;
    memory_.push_back(t);
  } else if (!memory_.empty()) {
    Tuple t = memory_.back();
    t.r = e.R;
    t.next = kTerminal;
    t.next_allowed = 0;
    memory_.back() = t;
  } else {
    return;
  }
  const std::size_t k = memory_.size() - 1;
  update(k, e.neighbours, e.neighbour_count);  // Algorithm 4
  if (backprop_) back_propagate(k, e.neighbours, e.neighbour_count);  // Algorithm 3
  in_flight_ = false;
}

// --------------------------------------------------------------------------------- MI-Q
MiqLearner::MiqLearner(const Scenario& s, const Grid& g, int agent, std::uint64_t run_seed)
    : Learner(s, g, agent), rng_(derive_seed(run_seed, stream::kAgent, static_cast<std::uint64_t>(agent))) {}

void MiqLearner::reset_episode(int) {
  memory_.clear();
  in_flight_ = false;
}

double miq_exploration(const MiqConfig& c, double training_ticks) {
  return c.p_stop + (c.p_start - c.p_stop) * std::exp(-c.lambda_d * training_ticks);
}

double MiqLearner::exploration(int tick_in_episode) const {
  return miq_exploration(s_->miq, static_cast<double>(ticks_) + tick_in_episode);
}

int MiqLearner::select(const DecisionContext& ctx) {
  // Algorithm 6: horizontal/vertical actions of A'_i first, else the diagonal ones.
  const ActionSet hv = ctx.restricted & kHorizontalVertical;
  const ActionSet subset = hv.empty() ? (ctx.restricted & kDiagonal) : hv;
  if (training_) {
    const double pr = rng_.uniform();
    if (pr < exploration(ctx.tick)) {
      std::uint32_t k = rng_.below(static_cast<std::uint32_t>(subset.size()));
      for (int a = 1; a <= kActions; ++a)
        if (subset.has(a) && k-- == 0) return a;
    }
  }
  keys_.build(ctx, key_.data());
  return greedy(key_.data(), subset);
}

void MiqLearner::observe(const DecisionContext& ctx, const Decision& d) {
  if (!training_) return;
  // A conflict re-plan discards the decision in flight (as in MC-Q): it was never carried
  // out, so it must not be credited with R(T).
  if (ctx.reason == DecisionReason::Conflict && in_flight_ && !memory_.empty()) memory_.pop_back();
  in_flight_ = d.kase != DecisionCase::Hover;
  if (d.kase == DecisionCase::Hover) return;
  keys_.build(ctx, key_.data());
  const std::int32_t row = table_.insert(key_.data());
  table_.row(row).allowed |= d.kase == DecisionCase::Restricted ? d.restricted.bits()
                                                                : static_cast<std::uint16_t>(1U << d.action);
  memory_.emplace_back(row, d.action);
}

void MiqLearner::episodic_update(QRow& row, int a, double R) {
  if (!(R > row.at(a))) return;
  for (int b = 1; b <= kActions; ++b)
    if (b != a && row.at(b) == R) row.at(b) = 0.0;  // renewal: the newest trajectory holds R
  row.at(a) = R;
  row.experienced |= static_cast<std::uint16_t>(1U << a);
}

void MiqLearner::end_episode(const EpisodeEnd& e) {
  if (!training_) return;
  for (const auto& [row, a] : memory_) episodic_update(table_.row(row), a, e.R);  // Algorithm 7
  memory_.clear();
  ticks_ += static_cast<std::uint64_t>(e.ticks);
}

}  // namespace uavcov
