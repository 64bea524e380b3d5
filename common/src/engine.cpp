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
  {
    agents_.push_back(std::make_unique<AgentCore>(grid_, i, make_untrained_policy(algo, s.decision.tie_break, grid_, i, &s.motion)));
    agents_.back()->set_keep_best(s.training.keep_best);
  }
}

Policy& Engine::policy(int i) {
  AgentCore& a = agent(i);
  return a.learner() != nullptr ? *a.learner() : a.policy();
}

namespace {
// The result hash: the world's trajectory hash mixed with T and the covered flag.
std::uint64_t finish_hash(std::uint64_t world_hash, double T, bool covered) {
  std::uint64_t tb;
  std::memcpy(&tb, &T, sizeof tb);
  return splitmix64(world_hash ^ tb ^ (static_cast<std::uint64_t>(covered) << 63));
}
}  // namespace

EpisodeResult run_episode(const Scenario& sc, const Grid& grid, World& world, Fleet& fleet,
                          const std::vector<Vec2>& starts, const EpisodeOptions& opt) {
  const int n = sc.agents.count;
  if (static_cast<int>(starts.size()) != n)
    throw std::invalid_argument("run_episode: " + std::to_string(starts.size()) + " start positions for " +
                                std::to_string(n) + " agents");
  EpisodeResult r;
  r.T_min = t_min(grid, n, sc.motion.v_max);
  r.episode = opt.episode;
  // Who takes part: the caller's mask (a fleet's coordinator knows of processes that died),
  // else the scripted process faults'.
  world.reset(starts, opt.episode,
              opt.alive.empty() && !sc.faults.processes.empty() ? ProcessSchedule(sc).alive_mask(n, opt.episode) : opt.alive);
  fleet.start(world);
  EpisodeObserver* const obs = opt.observer;
  if (obs) obs->begin(world, opt.mode.value_or(EpisodeMode::Untrained));

  std::unique_ptr<CoverageRecorder> curve;
  if (opt.coverage_curve) {
    curve = std::make_unique<CoverageRecorder>(sc.area.width, sc.area.height, sc.record.fine_cell, sc.sensing_radius);
  }

  std::vector<Decision> decisions;
  std::vector<const CellSet*> maps;
  for (;;) {
    world.sense();
    for (int i : world.killed_now()) {
      fleet.killed(i, world);
      if (obs) obs->killed(i, world);
    }
    if (opt.trajectory)
      for (int i = 0; i < n; ++i) r.positions.push_back(world.positions()[i]);
    if (opt.network) {
      EpisodeResult::NetworkTick nt;
      nt.graph = graph_metrics(world.positions(), world.alive_mask(), sc.comm_radius);
      nt.living = world.living();
      for (int i = 0; i < n; ++i)
        for (int j : world.neighbours(i)) {
          if (j <= i) continue;
          const LinkFilter::Verdict a = world.position_link(j, i), b = world.position_link(i, j);
          if (a.lost || b.lost)
            ++nt.lost_links;
          else if (a.delay_ticks > 0 || b.delay_ticks > 0)
            ++nt.delayed_links;
        }
      r.network.push_back(nt);
    }
    if (curve) {
      for (int i = 0; i < n; ++i) curve->add(world.positions()[i]);
      r.covered_area.push_back(curve->covered_area());
    }
    if (world.covered()) {
      r.covered = true;
      break;
    }
    if (world.timed_out() || world.living() == 0) break;
    // Round 0 asks the agents that reached their γ point; later rounds re-plan conflicts
    // (arbitrate() also finds those of links that appeared this tick).
    for (const std::vector<DecisionTask>* tasks = &world.decision_tasks();;) {
      if (!tasks->empty()) {
        ++r.rounds;
        fleet.decide(*tasks, decisions, maps);
        if (obs) obs->round(*tasks, decisions, maps);
        for (std::size_t k = 0; k < tasks->size(); ++k) {
          if (decisions[k].lost) {
            world.lose((*tasks)[k].agent, static_cast<LossCause>(decisions[k].lost_cause));
            continue;
          }
          if (is_diagonal(decisions[k].action)) ++r.diagonal_moves;
          world.submit((*tasks)[k].agent, decisions[k], *maps[k]);
        }
      }
      tasks = &world.arbitrate();
      if (tasks->empty()) break;
    }
    if (opt.trajectory)
      for (int i = 0; i < n; ++i) r.targets.push_back(world.next(i));
    fleet.end_tick();
    if (opt.on_tick) opt.on_tick(world);
    if (obs) obs->tick(world);
    world.integrate();
    if (!world.finite()) {
      int bad = 0;
      while (bad < n && std::isfinite(world.positions()[bad].x()) && std::isfinite(world.positions()[bad].y()) &&
             std::isfinite(world.velocities()[bad].x()) && std::isfinite(world.velocities()[bad].y()))
        ++bad;
      throw SimulationError("tick " + std::to_string(world.tick()) + ": agent " + std::to_string(bad) +
                            "'s position or velocity is not a finite number: the motion model diverged (check "
                            "motion.* against motion.dt; motion.speed_limit: none with large gains does this)");
    }
  }

  r.ticks = world.tick() + 1;
  r.T = world.time() + sc.episode.init_time;
  // The coordinator's part: R(T) for the whole team (4.7), 0 when the time ran out.
  r.R = team_reward(sc.reward, r.covered, r.T, r.T_min);
  r.min_separation = world.min_separation();
  r.min_separation_tick = world.min_separation_tick();
  r.near_miss_ticks = world.near_miss_ticks();
  r.decisions = world.decisions();
  r.conflicts = world.conflicts();
  r.unresolved_conflicts = world.unresolved_conflicts();
  r.lost_agents = world.lost();
  if (world.living() != n) r.alive_at_end = world.alive_mask();
  r.lost_exchanges = world.lost_exchanges();
  r.delayed_exchanges = world.delayed_exchanges();
  r.lost_positions = world.lost_positions();
  r.delayed_positions = world.delayed_positions();
  r.agents.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    r.agents[i].start = starts[i];
    r.agents[i].visits = world.visits(i);
    for (const Visit& v : r.agents[i].visits) r.repeat_visits += v.earlier_coverings > 0;
  }
  r.hash = finish_hash(world.hash(), r.T, r.covered);
  if (obs) obs->tick(world);  // the last tick: the loop ended before its decisions
  fleet.finish(r, world);
  if (obs) obs->finished(r, world);
  return r;
}


void LocalFleet::start(const World& w) {
  // At tick 0 the positions are the starts.
  for (auto& a : *agents_) a->start(w.episode(), mode_, w.positions(), w.alive_mask());
}

void LocalFleet::decide(const std::vector<DecisionTask>& tasks, std::vector<Decision>& decisions,
                        std::vector<const CellSet*>& maps) {
  decisions.clear();
  maps.clear();
  for (const DecisionTask& t : tasks) {
    AgentCore& a = *(*agents_)[static_cast<std::size_t>(t.agent)];
    decisions.push_back(a.decide(t.request));
    maps.push_back(&a.map());
  }
}

void LocalFleet::finish(const EpisodeResult& r, const World& w) {
  for (std::size_t i = 0; i < agents_->size(); ++i) {
    if (!w.alive(static_cast<int>(i))) continue;  // a lost UAV does not learn from this episode
    (*agents_)[i]->learn(r.R, r.T, r.ticks, w.neighbours(static_cast<int>(i)));
  }
  // Every agent has learned: what they deferred for their neighbours' questions is applied.
  for (auto& a : *agents_) a->settle();
}

EpisodeResult Engine::run(const std::vector<Vec2>& starts, const EpisodeOptions& opt) {
  EpisodeMode mode = EpisodeMode::Untrained;
  if (opt.mode)
    mode = *opt.mode;
  else if (const Learner* l = agents_.front()->learner())
    mode = l->training() ? EpisodeMode::Learning : EpisodeMode::Greedy;
  LocalFleet fleet(agents_, mode);
  if (opt.observer == nullptr && observer_ != nullptr) {
    EpisodeOptions o = opt;
    o.observer = observer_;
    o.mode = mode;
    return run_episode(scenario_, grid_, world_, fleet, starts, o);
  }
  return run_episode(scenario_, grid_, world_, fleet, starts, opt);
}

}  // namespace uavcov
