// The strong classical baseline `--algo route` (not part of the thesis; docs/model.md, "The
// route planner"): a min-max (makespan) multi-UAV route over the γ points, priced by the
// motion model itself and improved by local search, flown by the same motion model and asked
// through the same decision interface as the learners.
//
//  - Prices: StepCosts flies one lone UAV of the scenario's motion model (PD tracking, the
//    speed limit, the reach test of (4.5)) over every step of the nine actions, after every
//    previous step, and counts its ticks: a route's price is the ticks its UAV needs, from its
//    start position at rest, γ point after γ point. On the thesis' parameters a horizontal or
//    vertical step of a 6.25 m cell takes 13 ticks (6.5 s against 6.25 s at v_max), a diagonal
//    one 19 (9.5 s against 8.84 s), and a turn costs next to nothing.
//  - Start: the sweep baseline's division (sweep.h), each region along its boustrophedon, each
//    route beginning at its UAV's start cell (the γ point it flies to first).
//  - Local search, first improvement in a fixed order, until no move improves: relocate a
//    segment of one to three cells, either way round, next to a cell within two cells of it, in
//    its own route or another UAV's; reverse a stretch of a route (2-opt). A move is taken when
//    it makes the routes' prices, sorted from the longest, smaller in lexicographic order: the
//    makespan first, then the second longest, and so on. Then kicks (iterated local search):
//    a few random segments of the longest route moved, the search again, kept if better;
//    the draws from a fixed stream.
//  - Every agent computes the same plan from what the whole team knows (the start positions
//    and who takes part); when UAVs are lost, the living re-plan from the first plan and the
//    set of the living (the lost UAVs' cells inserted into the living routes, the search run
//    again), never from who heard of a loss when.
#pragma once
#include <array>
#include <vector>

#include "uavcov/decision.h"
#include "uavcov/grid.h"
#include "uavcov/scenario.h"

namespace uavcov {

class StepCosts {
 public:
  StepCosts(const Grid& g, const MotionConfig& m);
  // Ticks of one step `move` (actions 2..9) right after the step `prev` (0: from rest).
  int step(int prev, int move) const { return table_[static_cast<std::size_t>(prev)][static_cast<std::size_t>(move)]; }
  // Ticks from cell `from` to cell `to` along the Chebyshev path (diagonal steps first) after
  // the step `prev`; `last` gets the path's last step (prev when from == to).
  long hop(int prev, Cell from, Cell to, int& last) const;
  // Ticks from rest at `start` to the γ point of `c` (the world's first target).
  int from_start(const Vec2& start, Cell c) const;
  double dt() const { return dt_; }
  const MotionConfig& motion() const { return motion_; }

 private:
  std::array<std::array<int, 10>, 10> table_{};
  Grid grid_;
  MotionConfig motion_;
  double dt_;
};

struct RoutePlan {
  std::vector<std::vector<int>> routes;  // per agent: its γ points (cell indices) in order, its start cell first
  std::vector<long> ticks;               // per agent: the route's price (StepCosts)
  long makespan() const;
};

// The plan for the agents with alive[i] != 0 (empty: everyone) from their start positions.
// Every cell is on exactly one route (a start cell two UAVs share is on both). Deterministic.
RoutePlan plan_routes(const Grid& g, const StepCosts& c, const std::vector<Vec2>& starts, const std::vector<char>& alive);
// `base` with the routes of the agents not alive now given to the living: each cell of a lost
// route inserted where it costs least, then the local search again. Throws if nobody is alive.
RoutePlan replan_routes(const Grid& g, const StepCosts& c, const RoutePlan& base, const std::vector<Vec2>& starts,
                        const std::vector<char>& alive);
// The price of one route flown from `start` at rest.
long route_ticks(const Grid& g, const StepCosts& c, const Vec2& start, const std::vector<int>& route);

// The planner as one agent's Policy: towards the first γ point of its route not yet covered in
// its own fused map, one adjacent γ point at a time and never onto a neighbour's next γ point
// (as (5.7)-(5.8)); after a loss, along its share of the re-plan, re-ordered from where it is;
// with its route done, towards the nearest uncovered, unallocated γ point it knows of (as case
// 2); with its map full, it hovers.
class RoutePolicy : public Policy {
 public:
  RoutePolicy(const Grid& g, const MotionConfig& m, int agent) : grid_(&g), costs_(g, m), agent_(agent) {}
  bool plans() const override { return true; }
  void reset_team(const std::vector<Vec2>& starts, const std::vector<char>& alive) override;
  Decision plan(const DecisionContext& ctx, const DecisionRequest& req) override;
  int select(const DecisionContext& ctx) override;  // not asked: plans() is true

  const RoutePlan& plan_in_use() const { return current_; }
  const std::vector<int>& route() const { return route_; }
  int replans() const { return replans_; }

 private:
  const Grid* grid_;
  StepCosts costs_;
  int agent_;
  std::vector<Vec2> starts_;
  RoutePlan base_, current_;
  std::vector<char> alive_start_, alive_now_;
  std::vector<int> route_;
  std::size_t cursor_ = 0;
  int replans_ = 0;
};

}  // namespace uavcov
