#include "uavcov/engine.h"

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "uavcov/actions.h"
#include "uavcov/reward.h"
#include "uavcov/rng.h"

namespace uavcov {

CoverageRecorder::CoverageRecorder(double width, double height, double fine_cell, double sensing_radius)
    : w_(width),
      h_(height),
      f_(fine_cell),
      r_(sensing_radius),
      rows_(static_cast<int>(std::ceil(height / fine_cell))),
      cols_(static_cast<int>(std::ceil(width / fine_cell))),
      words_((cols_ + 63) / 64),
      bits_(static_cast<std::size_t>(rows_) * static_cast<std::size_t>(words_), 0) {}

void CoverageRecorder::reset() {
  std::fill(bits_.begin(), bits_.end(), 0);
  covered_ = 0;
}

void CoverageRecorder::add(const Vec2& p) {
  // Square (row, col) has its centre at ((col + 0.5) f, (row + 0.5) f), rows from y = 0.
  const int r0 = std::max(0, static_cast<int>(std::ceil((p.y() - r_) / f_ - 0.5)));
  const int r1 = std::min(rows_ - 1, static_cast<int>(std::floor((p.y() + r_) / f_ - 0.5)));
  for (int row = r0; row <= r1; ++row) {
    const double dy = (row + 0.5) * f_ - p.y();
    const double half2 = r_ * r_ - dy * dy;
    if (half2 < 0) continue;
    const double half = std::sqrt(half2);
    const int c0 = std::max(0, static_cast<int>(std::ceil((p.x() - half) / f_ - 0.5)));
    const int c1 = std::min(cols_ - 1, static_cast<int>(std::floor((p.x() + half) / f_ - 0.5)));
    if (c0 > c1) continue;
    std::uint64_t* line = &bits_[static_cast<std::size_t>(row) * static_cast<std::size_t>(words_)];
    for (int w = c0 >> 6; w <= (c1 >> 6); ++w) {
      const int lo = std::max(c0, w << 6) - (w << 6);
      const int hi = std::min(c1, (w << 6) + 63) - (w << 6);
      const std::uint64_t mask = (hi == 63 ? ~std::uint64_t{0} : ((std::uint64_t{1} << (hi + 1)) - 1)) &
                                 ~((std::uint64_t{1} << lo) - 1);
      covered_ += __builtin_popcountll(mask & ~line[w]);
      line[w] |= mask;
    }
  }
}

Engine::Engine(const Scenario& s, Algorithm algo)
    : scenario_(s), grid_(s.area.width, s.area.height, s.sensing_radius), world_(scenario_, grid_) {
  for (int i = 0; i < s.agents.count; ++i)
    brains_.push_back(std::make_unique<Brain>(grid_, i, make_untrained_policy(algo, s.decision.tie_break)));
}

void Engine::set_policy(int i, std::unique_ptr<Policy> p) { brains_[i] = std::make_unique<Brain>(grid_, i, std::move(p)); }

EpisodeResult Engine::run(const std::vector<Vec2>& starts, const EpisodeOptions& opt) {
  const int n = scenario_.agents.count;
  if (static_cast<int>(starts.size()) != n)
    throw std::invalid_argument("Engine::run: " + std::to_string(starts.size()) + " start positions for " +
                                std::to_string(n) + " agents");
  EpisodeResult r;
  r.T_min = t_min(grid_, n, scenario_.motion.v_max);
  world_.reset(starts);
  for (int i = 0; i < n; ++i) brains_[i]->reset(world_.current(i));

  std::unique_ptr<CoverageRecorder> curve;
  if (opt.coverage_curve) {
    curve = std::make_unique<CoverageRecorder>(scenario_.area.width, scenario_.area.height, scenario_.record.fine_cell,
                                               scenario_.sensing_radius);
    r.fine_cell = scenario_.record.fine_cell;
  }

  for (;;) {
    world_.sense();
    if (opt.trajectory)
      for (int i = 0; i < n; ++i) r.positions.push_back(world_.positions()[i]);
    if (curve) {
      for (int i = 0; i < n; ++i) curve->add(world_.positions()[i]);
      r.covered_area.push_back(curve->covered_area());
    }
    if (world_.covered()) {
      r.covered = true;
      break;
    }
    if (world_.timed_out()) break;
    // Round 0 asks the agents that reached their γ point; later rounds re-plan conflicts.
    for (const std::vector<DecisionTask>* tasks = &world_.decision_tasks();;) {
      for (const DecisionTask& t : *tasks) {
        Brain& b = *brains_[t.agent];
        const Decision d = b.decide(t.request);
        if (is_diagonal(d.action)) ++r.diagonal_moves;
        world_.submit(t.agent, d, b.map());
      }
      tasks = &world_.arbitrate();
      if (tasks->empty()) break;
    }
    if (opt.trajectory)
      for (int i = 0; i < n; ++i) r.targets.push_back(world_.next(i));
    for (auto& b : brains_) b->policy().commit();
    if (opt.on_tick) opt.on_tick(world_);
    world_.integrate();
  }

  // The coordinator's part: R(T) for the whole team (4.7), 0 when the time ran out.
  r.R = r.covered ? episodic_reward(scenario_.reward, world_.time() + scenario_.episode.init_time, r.T_min) : 0.0;
  for (int i = 0; i < n; ++i) {
    EpisodeEnd end;
    end.R = r.R;
    end.T = world_.time() + scenario_.episode.init_time;
    end.ticks = world_.tick() + 1;
    end.neighbours = world_.neighbours(i).data();
    end.neighbour_count = static_cast<int>(world_.neighbours(i).size());
    brains_[i]->policy().end_episode(end);
  }
  for (auto& b : brains_) b->policy().commit();

  r.ticks = world_.tick() + 1;
  r.T = world_.time() + scenario_.episode.init_time;
  r.min_separation = world_.min_separation();
  r.min_separation_tick = world_.min_separation_tick();
  r.near_miss_ticks = world_.near_miss_ticks();
  r.decisions = world_.decisions();
  r.conflicts = world_.conflicts();
  r.unresolved_conflicts = world_.unresolved_conflicts();
  r.agents.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    r.agents[i].start = starts[i];
    r.agents[i].visits = world_.visits(i);
    for (const Visit& v : r.agents[i].visits) r.repeat_visits += v.earlier_coverings > 0;
  }
  std::uint64_t tb;
  std::memcpy(&tb, &r.T, sizeof tb);
  r.hash = splitmix64(world_.hash() ^ tb ^ (static_cast<std::uint64_t>(r.covered) << 63));
  return r;
}

}  // namespace uavcov
