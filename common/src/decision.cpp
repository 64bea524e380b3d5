#include "uavcov/decision.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "uavcov/route.h"
#include "uavcov/sweep.h"

namespace uavcov {

int pick_tied(ActionSet candidates, TieBreak rule) {
  if (candidates.empty()) return 0;
  if (rule == TieBreak::LowestAction) {
    for (int a = 1; a <= kActions; ++a)
      if (candidates.has(a)) return a;
  } else {
    for (int a = kActions; a >= 1; --a)
      if (candidates.has(a)) return a;
  }
  return 0;
}

const char* mode_name(EpisodeMode m) {
  switch (m) {
    case EpisodeMode::Untrained: return "untrained";
    case EpisodeMode::Learning: return "learning";
    case EpisodeMode::Greedy: return "greedy";
    case EpisodeMode::GreedyBest: return "greedy-best";
  }
  return "?";
}

const char* algorithm_name(Algorithm a) {
  return a == Algorithm::Mcq ? "mcq" : a == Algorithm::Miq ? "miq" : a == Algorithm::Sweep ? "sweep" : "route";
}

Algorithm parse_algorithm(const std::string& name) {
  if (name == "mcq") return Algorithm::Mcq;
  if (name == "miq") return Algorithm::Miq;
  if (name == "sweep") return Algorithm::Sweep;
  if (name == "route") return Algorithm::Route;
  throw ScenarioError("--algo: unknown algorithm '" + name + "' (allowed: mcq, miq, sweep, route)");
}

Algorithm parse_learning_algorithm(const std::string& name, const std::string& what) {
  const Algorithm a = parse_algorithm(name);
  if (!learns(a))
    throw ScenarioError(what + ": --algo " + name + " is a planner that does not learn (allowed: mcq, miq); run it "
                        "with episode or eval, or in a batch's untrained mode");
  return a;
}

int UntrainedMcqPolicy::select(const DecisionContext& ctx) { return pick_tied(ctx.restricted, tie_); }

int UntrainedMiqPolicy::select(const DecisionContext& ctx) {
  const ActionSet hv = ctx.restricted & kHorizontalVertical;
  return pick_tied(hv.empty() ? (ctx.restricted & kDiagonal) : hv, tie_);
}

std::unique_ptr<Policy> make_untrained_policy(Algorithm a, TieBreak t, const Grid& g, int agent,
                                              const MotionConfig* motion) {
  if (a == Algorithm::Sweep) return std::make_unique<SweepPolicy>(g, agent);
  if (a == Algorithm::Route) {
    if (!motion) throw std::logic_error("make_untrained_policy: the route planner needs the motion model");
    return std::make_unique<RoutePolicy>(g, *motion, agent);
  }
  if (a == Algorithm::Mcq) return std::make_unique<UntrainedMcqPolicy>(t);
  return std::make_unique<UntrainedMiqPolicy>(t);
}

namespace {
bool allocated(Cell c, const NeighbourView* nb, int count) {
  for (int j = 0; j < count; ++j)
    if (nb[j].next == c) return true;
  return false;
}
}  // namespace

Decision planned_step(const Grid& g, const DecisionContext& ctx, const DecisionRequest& req, Cell goal) {
  Decision d;
  d.kase = DecisionCase::Planned;
  if (!goal.valid()) goal = nearest_unallocated(g, *ctx.map, ctx.neighbours, ctx.neighbour_count, req.position);
  if (!goal.valid()) {
    d.kase = DecisionCase::Hover;
    d.action = 1;
    return d;
  }
  d.action = step_towards(g, ctx.current, goal, ctx.neighbours, ctx.neighbour_count);
  return d;
}

ActionSet restricted_actions(const Grid& g, Cell current, const CellSet& map, const NeighbourView* nb, int count) {
  ActionSet out;
  const ActionSet in_grid = boundary_actions(g, current);
  for (int a = 1; a <= kActions; ++a) {
    if (!in_grid.has(a)) continue;
    const Cell t = apply_action(current, a);
    if (!map.test(g.index(t)) && !allocated(t, nb, count)) out.add(a);
  }
  return out;
}

Cell nearest_unallocated(const Grid& g, const CellSet& map, const NeighbourView* nb, int count, const Vec2& position) {
  // Rings of cells around the one holding `position`, outwards: every centre in ring k (the
  // cells k rows or columns away) is at least (k - 1/2) cells away along one axis, so once
  // that bound passes the best distance found, no farther ring can hold a closer point. The
  // result is the linear scan's (the smallest distance; ties: the lowest index), in time
  // that grows with the distance to the answer, not with the map.
  int best = -1;
  double best_d2 = std::numeric_limits<double>::infinity();
  auto consider = [&](int row, int col) {
    const Cell c{row, col};
    const int i = g.index(c);
    if (map.test(i) || allocated(c, nb, count)) return;
    const double d2 = (g.centre(c) - position).squaredNorm();
    if (d2 < best_d2 || (d2 == best_d2 && i < best)) {
      best_d2 = d2;
      best = i;
    }
  };
  constexpr int kPlainScanUpTo = 256;  // cells: on a small map the plain scan is cheaper
  if (g.cells() <= kPlainScanUpTo) {
    for (int i = 0; i < g.cells(); ++i) consider(i / g.cols(), i % g.cols());
    return best < 0 ? kNoCell : g.cell(best);
  }
  const Cell at = g.nearest(position);
  const double side = std::min(g.cell_width(), g.cell_height());
  const int rings = std::max({at.row, g.rows() - 1 - at.row, at.col, g.cols() - 1 - at.col});
  for (int k = 0; k <= rings; ++k) {
    const double bound = (k - 0.5) * side * (1 - 1e-9);
    if (k > 0 && bound > 0 && bound * bound > best_d2) break;
    const int r0 = at.row - k, r1 = at.row + k, c0 = at.col - k, c1 = at.col + k;
    for (int col = std::max(c0, 0); col <= std::min(c1, g.cols() - 1); ++col) {
      if (r0 >= 0) consider(r0, col);
      if (r1 < g.rows() && r1 != r0) consider(r1, col);
    }
    for (int row = std::max(r0 + 1, 0); row <= std::min(r1 - 1, g.rows() - 1); ++row) {
      if (c0 >= 0) consider(row, c0);
      if (c1 < g.cols() && c1 != c0) consider(row, c1);
    }
  }
  return best < 0 ? kNoCell : g.cell(best);
}

int step_towards(const Grid& g, Cell current, Cell goal, const NeighbourView* nb, int count) {
  const Vec2 target = g.centre(goal);
  const ActionSet in_grid = boundary_actions(g, current);
  int best = 1;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int a = 1; a <= kActions; ++a) {
    if (!in_grid.has(a)) continue;
    const Cell c = apply_action(current, a);
    if (allocated(c, nb, count)) continue;
    const double d2 = (g.centre(c) - target).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = a;
    }
  }
  return best;
}

Brain::Brain(const Grid& g, int id, std::unique_ptr<Policy> policy)
    : grid_(&g), id_(id), policy_(std::move(policy)), map_(g.cells()) {}

void Brain::reset(Cell initial, int episode, const std::vector<Vec2>& starts, const std::vector<char>& alive) {
  map_.clear();
  current_ = initial;
  next_ = initial;
  hovering_ = false;
  policy_->reset_episode(episode);
  policy_->reset_team(starts, alive);
}

Decision Brain::decide(const DecisionRequest& req) {
  const DecisionContext* ctx = begin(req);
  return finish(ctx != nullptr ? policy_->select(*ctx) : 0);
}

const DecisionContext* Brain::begin(const DecisionRequest& req) {
  const Grid& g = *grid_;
  if (req.reason == DecisionReason::Reached) {
    map_.set(g.index(next_));  // own coverage of the γ point just reached
    current_ = next_;
  }
  for (int j = 0; j < req.neighbour_count; ++j) map_.unite(*req.neighbours[j].map);  // (3.14)

  DecisionContext& ctx = ctx_;
  ctx = DecisionContext{};
  ctx.agent = id_;
  ctx.tick = req.tick;
  ctx.reason = req.reason;
  ctx.current = current_;
  ctx.position = req.position;
  ctx.map = &map_;
  ctx.neighbours = req.neighbours;
  ctx.neighbour_count = req.neighbour_count;
  ctx.coverings = &req.coverings;
  ctx.arrival_coverings = req.arrival_coverings;
  ctx.restricted = restricted_actions(g, current_, map_, req.neighbours, req.neighbour_count);

  Decision& d = pending_;
  d = Decision{};
  d.restricted = ctx.restricted;
  choosing_ = false;
  if (policy_->plans()) {
    const Decision p = policy_->plan(ctx, req);
    d.kase = p.kase;
    d.action = p.action;
    hovering_ = p.kase == DecisionCase::Hover;
  } else if (!ctx.restricted.empty()) {
    d.kase = DecisionCase::Restricted;
    choosing_ = true;
    return &ctx_;
  } else {
    const Cell goal = nearest_unallocated(g, map_, req.neighbours, req.neighbour_count, req.position);
    if (goal.valid()) {
      d.kase = DecisionCase::Nearest;
      d.action = step_towards(g, current_, goal, req.neighbours, req.neighbour_count);
    } else {
      d.kase = DecisionCase::Hover;
      d.action = 1;
      hovering_ = true;
    }
  }
  return nullptr;
}

Decision Brain::finish(int action) {
  Decision& d = pending_;
  if (choosing_) {
    if (action < 1 || action > kActions || !d.restricted.has(action))
      throw std::invalid_argument("agent " + std::to_string(id_) + " at tick " + std::to_string(ctx_.tick) + ": action " +
                                  std::to_string(action) + " is not one of its restricted actions A'_i");
    d.action = action;
    choosing_ = false;
  }
  d.target = apply_action(current_, d.action);
  next_ = d.target;
  policy_->observe(ctx_, d);
  return d;
}

}  // namespace uavcov
