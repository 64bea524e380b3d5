#include "uavcov/world.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "uavcov/actions.h"
#include "uavcov/rng.h"

namespace uavcov {

namespace {
std::uint64_t bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}
}  // namespace

World::World(const Scenario& s, const Grid& g)
    : grid_(g),
      motion_(s.motion),
      n_(s.agents.count),
      dt_(s.motion.dt),
      eps2_(s.motion.epsilon * s.motion.epsilon),
      rc2_(s.comm_radius * s.comm_radius),
      timeout_(s.episode.timeout_factor * s.agents.count * t_min(g, s.agents.count, s.motion.v_max)),
      rule_(s.decision.conflict_rule),
      near2_(s.record.near_miss * s.record.near_miss),
      p_(n_), v_(n_), u_(n_), w_(n_), current_(n_), next_(n_), last_reached_(n_), arrival_coverings_(n_), hovering_(n_), nbr_(n_), coverings_(g.cells()),
      visits_(n_), shared_map_(n_, CellSet(g.cells())), staged_map_(n_, CellSet(g.cells())), staged_next_(n_),
      staged_hover_(n_), staged_(n_), views_(n_), loser_(n_),
      prev_nbr_(n_),
      s_(&s),
      filter_(s),
      schedule_(s),
      recover_cells_(s.faults.lost_cells == LostCells::Recover),
      alive_(static_cast<std::size_t>(n_), 1),
      kill_at_(static_cast<std::size_t>(n_), -1) {
  if (s.safety.enabled) safety_.emplace(s.safety.min_separation, s.motion.v_max, s.motion.dt);
  has_kills_ = false;
  for (const ProcessFault& f : s.faults.processes)
    has_kills_ = has_kills_ || (f.role == FaultRole::Agent && f.kind == ProcessFaultKind::Kill);
  for (int i = 0; i < n_; ++i) {
    nbr_[i].reserve(n_);
    views_[i].reserve(n_);
  }
  tasks_.reserve(n_);
  reached_.reserve(n_);
  if (filter_.max_delay_ticks() > 0) {
    versions_.resize(static_cast<std::size_t>(n_));
    p_hist_.assign(static_cast<std::size_t>(filter_.max_delay_ticks() + 1), std::vector<Vec2>(static_cast<std::size_t>(n_)));
  }
}


void World::reset(const std::vector<Vec2>& starts, int episode, const std::vector<char>& alive) {
  tick_ = 0;
  round_ = 0;
  hash_ = 0x7a1ec70a11ULL;
  finite_ = true;
  min_sep_ = std::numeric_limits<double>::infinity();
  min_sep_tick_ = 0;
  near_miss_ticks_ = 0;
  decisions_ = conflicts_ = unresolved_ = 0;
  covered_cells_ = 0;
  episode_ = episode;
  filter_.begin_episode(episode);
  lost_.clear();
  killed_now_.clear();
  lost_exchanges_ = delayed_exchanges_ = lost_positions_ = delayed_positions_ = 0;
  std::fill(coverings_.begin(), coverings_.end(), 0);
  living_ = 0;
  for (int i = 0; i < n_; ++i) {
    p_[i] = starts[i];
    v_[i] = Vec2::Zero();
    current_[i] = next_[i] = grid_.nearest(starts[i]);
    last_reached_[i] = kNoCell;
    hovering_[i] = 0;
    shared_map_[i].clear();
    visits_[i].clear();
    alive_[static_cast<std::size_t>(i)] = alive.empty() ? 1 : alive[static_cast<std::size_t>(i)];
    living_ += alive_[static_cast<std::size_t>(i)];
    kill_at_[static_cast<std::size_t>(i)] = has_kills_ ? schedule_.kill_tick(i, episode) : -1;
    if (!versions_.empty()) {
      versions_[static_cast<std::size_t>(i)].clear();
      versions_[static_cast<std::size_t>(i)].push_back(Version{-1, current_[i], next_[i], shared_map_[i]});
    }
  }
  for (auto& l : nbr_) l.clear();
}

void World::lose(int i, LossCause cause) {
  if (!alive_[static_cast<std::size_t>(i)]) return;
  alive_[static_cast<std::size_t>(i)] = 0;
  --living_;
  lost_.push_back(LostAgent{i, episode_, tick_, cause});
  for (auto& l : nbr_) l.erase(std::remove(l.begin(), l.end(), i), l.end());
  nbr_[i].clear();
  staged_[i] = 0;
  reached_.erase(std::remove(reached_.begin(), reached_.end(), i), reached_.end());
  if (recover_cells_) recount_coverage();
}

void World::recount_coverage() {
  // What the living know: the maps they shared and the points they reached themselves. The
  // rest of what the lost UAV covered went down with it.
  CellSet known(grid_.cells());
  for (int j = 0; j < n_; ++j) {
    if (!alive_[static_cast<std::size_t>(j)]) continue;
    known.unite(shared_map_[j]);
    for (const Visit& v : visits_[j]) known.set(grid_.index(v.cell));
  }
  for (int c = 0; c < grid_.cells(); ++c)
    if (!known.test(c)) coverings_[static_cast<std::size_t>(c)] = 0;
  covered_cells_ = known.count();
}

void World::sense() {
  reached_.clear();
  killed_now_.clear();
  if (has_kills_)
    for (int i = 0; i < n_; ++i)
      if (kill_at_[static_cast<std::size_t>(i)] == tick_ && alive_[static_cast<std::size_t>(i)]) {
        lose(i, LossCause::Scripted);
        killed_now_.push_back(i);
      }
  // Pairs are looked for only within R = max(r_c, record.near_miss), through buckets of side
  // R: linear in N for a spread-out fleet instead of all N (N - 1) / 2 pairs. Beyond R a pair
  // is neither linked nor a near miss; it can only lower the minimum separation while that
  // is still above R, and then every pair is measured.
  std::swap(nbr_, prev_nbr_);
  for (int i = 0; i < n_; ++i) nbr_[i].clear();
  bool near = false;
  new_links_ = tick_ == 0;
  double dmin2 = std::numeric_limits<double>::infinity();
  auto pair_at = [&](int i, int j) {  // i < j, both alive
    const double d2 = (p_[j] - p_[i]).squaredNorm();
    dmin2 = std::min(dmin2, d2);
    near = near || d2 < near2_;
    if (d2 <= rc2_) {
      nbr_[i].push_back(j);
      nbr_[j].push_back(i);
    }
  };
  const double R = std::sqrt(std::max(rc2_, near2_));
  // Every pair for a small fleet (cheaper than the buckets) and while the minimum
  // separation is above R (also the first tick: it is infinite).
  if (n_ <= kAllPairsUpTo || !(min_sep_ <= R)) {
    for (int i = 0; i < n_; ++i) {
      if (!alive_[static_cast<std::size_t>(i)]) continue;
      for (int j = i + 1; j < n_; ++j)
        if (alive_[static_cast<std::size_t>(j)]) pair_at(i, j);
    }
  } else {
    double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
    for (int i = 0; i < n_; ++i)
      if (alive_[static_cast<std::size_t>(i)]) {
        x0 = std::min(x0, p_[i].x());
        y0 = std::min(y0, p_[i].y());
        x1 = std::max(x1, p_[i].x());
        y1 = std::max(y1, p_[i].y());
      }
    // Buckets at least R wide, and at most 2^20 a side.
    const double side = std::max({R, (x1 - x0) / 1048576.0, (y1 - y0) / 1048576.0});
    bucket_.clear();
    for (int i = 0; i < n_; ++i)
      if (alive_[static_cast<std::size_t>(i)]) {
        const auto bx = static_cast<std::uint64_t>((p_[i].x() - x0) / side);
        const auto by = static_cast<std::uint64_t>((p_[i].y() - y0) / side);
        bucket_.push_back({bx << 32 | by, i});
      }
    std::sort(bucket_.begin(), bucket_.end());
    for (const auto& [key, i] : bucket_) {
      const std::uint64_t bx = key >> 32, by = key & 0xffffffffULL;
      for (std::uint64_t x = bx == 0 ? 0 : bx - 1; x <= bx + 1; ++x) {
        const std::uint64_t ylo = by == 0 ? 0 : by - 1;
        auto it = std::lower_bound(bucket_.begin(), bucket_.end(), std::pair<std::uint64_t, int>{x << 32 | ylo, -1});
        for (; it != bucket_.end() && it->first <= (x << 32 | (by + 1)); ++it)
          if (it->second > i) pair_at(i, it->second);
      }
    }
    // nbr_[i] in increasing id order, as every other loop over neighbours expects.
    for (int i = 0; i < n_; ++i) std::sort(nbr_[i].begin(), nbr_[i].end());
  }
  if (dmin2 < min_sep_ * min_sep_) {
    min_sep_ = std::sqrt(dmin2);
    min_sep_tick_ = tick_;
  }
  // A link that appeared: in nbr_ now, not at the last sense().
  for (int i = 0; i < n_ && !new_links_; ++i)
    for (int j : nbr_[i])
      if (j > i && !std::binary_search(prev_nbr_[i].begin(), prev_nbr_[i].end(), j)) {
        new_links_ = true;
        break;
      }
  near_miss_ticks_ += near;
  if (!p_hist_.empty()) p_hist_[static_cast<std::size_t>(tick_) % p_hist_.size()] = p_;
  for (int i = 0; i < n_; ++i) {
    if (hovering_[i] || !alive_[static_cast<std::size_t>(i)]) continue;
    if ((p_[i] - grid_.centre(next_[i])).squaredNorm() < eps2_) {
      // Reaching again the point it last reached is staying there (action 1 while blocked,
      // case 2): the agent decides again but has not covered the point once more.
      const int idx = grid_.index(next_[i]);
      arrival_coverings_[i] = coverings_[idx];
      if (next_[i] != last_reached_[i]) {
        visits_[i].push_back(Visit{tick_, next_[i], coverings_[idx]});
        if (coverings_[idx]++ == 0) ++covered_cells_;
        last_reached_[i] = next_[i];
      }
      current_[i] = next_[i];
      reached_.push_back(i);
    }
  }
}

const World::Version& World::version_at(int j, int tick) const {
  const auto& v = versions_[static_cast<std::size_t>(j)];
  // The newest version recorded at or before `tick` (the first one is from the reset).
  auto it = std::upper_bound(v.begin(), v.end(), tick, [](int t, const Version& x) { return t < x.tick; });
  return it == v.begin() ? v.front() : *(it - 1);
}

void World::record_version(int j) {
  auto& v = versions_[static_cast<std::size_t>(j)];
  if (!v.empty() && v.back().tick == tick_)
    v.back() = Version{tick_, current_[j], next_[j], shared_map_[j]};
  else
    v.push_back(Version{tick_, current_[j], next_[j], shared_map_[j]});
  // Keep the newest version older than any delay can reach back to, and all after it.
  const int oldest = tick_ - filter_.max_delay_ticks();
  while (v.size() > 1 && v[1].tick <= oldest) v.pop_front();
}

DecisionTask World::make_task(int i, DecisionReason why) {
  auto& views = views_[i];
  views.clear();
  if (!filter_.active()) {
    for (int j : nbr_[i]) views.push_back(NeighbourView{j, current_[j], next_[j], &shared_map_[j]});
  } else {
    for (int j : nbr_[i]) {
      const LinkFilter::Verdict v = filter_.exchange(LinkFilter::Kind::Decision, tick_, round_, j, i);
      if (v.lost) {
        ++lost_exchanges_;
        continue;
      }
      if (v.delay_ticks > 0 && !versions_.empty()) {
        ++delayed_exchanges_;
        const Version& old = version_at(j, tick_ - v.delay_ticks);
        views.push_back(NeighbourView{j, old.current, old.next, &old.map});
      } else {
        views.push_back(NeighbourView{j, current_[j], next_[j], &shared_map_[j]});
      }
    }
  }
  DecisionTask t;
  t.agent = i;
  t.request.tick = tick_;
  t.request.round = round_;
  t.request.reason = why;
  t.request.arrival_coverings = why == DecisionReason::Reached ? arrival_coverings_[i] : -1;
  t.request.position = p_[i];
  t.request.alive = &alive_;
  t.request.neighbours = views.data();
  t.request.neighbour_count = static_cast<int>(views.size());
  for (int a = 1; a <= kActions; ++a) {
    const Cell c = apply_action(current_[i], a);
    t.request.coverings[static_cast<std::size_t>(a)] = grid_.contains(c) ? coverings_[grid_.index(c)] : -1;
  }
  return t;
}

const std::vector<DecisionTask>& World::decision_tasks() {
  round_ = 0;
  tasks_.clear();
  for (int i : reached_) tasks_.push_back(make_task(i, DecisionReason::Reached));
  return tasks_;
}

void World::submit(int i, const Decision& d, const CellSet& map) {
  if (!alive_[static_cast<std::size_t>(i)]) return;  // lost while deciding
  staged_[i] = 1;
  staged_next_[i] = d.target;
  staged_hover_[i] = d.kase == DecisionCase::Hover;
  staged_map_[i] = map;
  ++decisions_;
}

const std::vector<DecisionTask>& World::arbitrate() {
  bool changed = new_links_;
  new_links_ = false;  // links are new only for the first round of a tick
  for (int i = 0; i < n_; ++i) {
    if (!staged_[i]) continue;
    staged_[i] = 0;
    changed = true;
    next_[i] = staged_next_[i];
    hovering_[i] = staged_hover_[i];
    shared_map_[i] = staged_map_[i];
    if (!versions_.empty()) record_version(i);
  }
  tasks_.clear();
  // A conflict needs two neighbours with the same next γ point: it can only appear where a
  // decision changed a next point or a link appeared. Otherwise there is nothing to look at.
  if (!changed) return tasks_;
  bool any = false;
  std::fill(loser_.begin(), loser_.end(), 0);
  for (int i = 0; i < n_; ++i) {
    for (int j : nbr_[i]) {
      if (j <= i || next_[i] != next_[j]) continue;
      // i < j: decide which of the two keeps the point.
      bool i_keeps;
      if (hovering_[i] != hovering_[j]) {
        i_keeps = hovering_[i] != 0;
      } else if (rule_ == ConflictRule::Closer) {
        const Vec2 c = grid_.centre(next_[i]);
        const double di = (p_[i] - c).squaredNorm(), dj = (p_[j] - c).squaredNorm();
        i_keeps = di <= dj;
      } else {
        i_keeps = true;
      }
      loser_[i_keeps ? j : i] = 1;
      any = true;
    }
  }
  if (!any) return tasks_;
  ++round_;
  if (round_ > n_ + 1) {  // a bound on re-plan rounds; whatever is left is counted
    for (int i = 0; i < n_; ++i) unresolved_ += loser_[i];
    return tasks_;
  }
  for (int i = 0; i < n_; ++i) {
    if (!loser_[i]) continue;
    ++conflicts_;
    tasks_.push_back(make_task(i, DecisionReason::Conflict));
  }
  return tasks_;
}

void World::integrate() {
  mix(static_cast<std::uint64_t>(tick_));
  for (int i = 0; i < n_; ++i) mix(static_cast<std::uint64_t>(grid_.index(next_[i])) << 1 | hovering_[i]);
  for (int i = 0; i < n_; ++i) {
    if (!alive_[static_cast<std::size_t>(i)]) continue;
    Vec2 f = Vec2::Zero();
    if (!filter_.active()) {
      for (int j : nbr_[i]) f += motion_.pair_force(p_[j] - p_[i]);
    } else {
      for (int j : nbr_[i]) {
        const LinkFilter::Verdict v = filter_.exchange(LinkFilter::Kind::Position, tick_, 0, j, i);
        if (v.lost) {
          ++lost_positions_;
          continue;
        }
        Vec2 pj = p_[j];
        if (v.delay_ticks > 0 && !p_hist_.empty()) {
          ++delayed_positions_;
          const int t = std::max(0, tick_ - v.delay_ticks);
          pj = p_hist_[static_cast<std::size_t>(t) % p_hist_.size()][static_cast<std::size_t>(j)];
        }
        f += motion_.pair_force(pj - p_[i]);
      }
    }
    u_[i] = motion_.config().c_alpha * f + motion_.tracking(p_[i], v_[i], grid_.centre(next_[i]));
  }
  if (safety_) {
    // The safety layer (docs/model.md): every living agent's next velocity, filtered
    // together, on the world's own positions (onboard ranging, not the links).
    for (int i = 0; i < n_; ++i)
      if (alive_[static_cast<std::size_t>(i)]) w_[i] = motion_.next_velocity(v_[i], u_[i]);
    safety_->apply(p_, v_, w_, alive_);
  }
  for (int i = 0; i < n_; ++i) {
    if (alive_[static_cast<std::size_t>(i)]) {
      if (safety_)
        motion_.advance(p_[i], v_[i], w_[i]);
      else
        motion_.integrate(p_[i], v_[i], u_[i]);
      finite_ = finite_ && std::isfinite(p_[i].x()) && std::isfinite(p_[i].y()) && std::isfinite(v_[i].x()) &&
                std::isfinite(v_[i].y());
    }
    mix(bits(p_[i].x()));
    mix(bits(p_[i].y()));
    mix(bits(v_[i].x()));
    mix(bits(v_[i].y()));
  }
  ++tick_;
}

}  // namespace uavcov
