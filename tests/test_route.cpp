// The strong classical baseline --algo route (route.h; not part of the thesis): the motion
// model's step prices, plans that cover every γ point once, the search that only improves,
// the flown time against the planned one, re-planning when a UAV is lost, and the goal of
// issue 25 on the paper's area.
#include <catch2/catch.hpp>

#include <algorithm>
#include <set>

#include "helpers.h"
#include "uavcov/engine.h"
#include "uavcov/eval.h"
#include "uavcov/motion.h"
#include "uavcov/route.h"
#include "uavcov/sweep.h"

using namespace uavcov;

namespace {
// Every cell on exactly one living route, but for start cells two UAVs share; each route
// begins at its UAV's start cell; routes of the dead are empty.
void check_plan(const Grid& g, const RoutePlan& p, const std::vector<Vec2>& starts, const std::vector<char>& alive) {
  std::vector<int> seen(static_cast<std::size_t>(g.cells()), 0);
  std::set<int> start_cells;
  for (std::size_t a = 0; a < p.routes.size(); ++a) {
    if (!alive[a]) {
      CHECK(p.routes[a].empty());
      continue;
    }
    REQUIRE_FALSE(p.routes[a].empty());
    CHECK(p.routes[a].front() == g.index(g.nearest(starts[a])));
    start_cells.insert(p.routes[a].front());
    for (int c : p.routes[a]) ++seen[static_cast<std::size_t>(c)];
  }
  for (int c = 0; c < g.cells(); ++c) {
    INFO("cell " << c);
    if (start_cells.count(c))
      CHECK(seen[static_cast<std::size_t>(c)] >= 1);
    else
      CHECK(seen[static_cast<std::size_t>(c)] == 1);
  }
}
}  // namespace

TEST_CASE("route prices are the motion model's ticks: 13 for a side step of the paper's grid, 19 for a diagonal",
          "[route]") {
  const Scenario s = test::paper(50);
  const Grid g(50, 50, 4.5);
  const StepCosts c(g, s.motion);
  for (int prev = 0; prev <= kActions; ++prev)
    for (int m = 2; m <= kActions; ++m) {
      INFO("after step " << prev << ", step " << m);
      // A turn costs at most a tick: the PD tracking has nearly stopped the UAV at the reach test.
      if (is_diagonal(m))
        CHECK((c.step(prev, m) >= 18 && c.step(prev, m) <= 20));
      else
        CHECK((c.step(prev, m) >= 13 && c.step(prev, m) <= 14));
    }
  CHECK(c.step(0, 2) == 13);
  CHECK(c.step(0, 3) == 19);
  // A hop of three cells right and one up: one diagonal step, then two side steps.
  int last = 0;
  CHECK(c.hop(0, Cell{4, 1}, Cell{3, 4}, last) == c.step(0, 3) + c.step(3, 2) + c.step(2, 2));
  CHECK(last == 2);
  // Slower UAVs take longer.
  Scenario slow = test::with(s, {"motion.v_max=0.5"});
  CHECK(StepCosts(g, slow.motion).step(0, 2) > c.step(0, 2));
}

TEST_CASE("route plans cover every γ point once, start where the UAVs start, are deterministic and better than their start",
          "[route]") {
  const Scenario base = test::paper(50);
  struct Case {
    double w, h;
    int n;
  };
  for (const Case& k : {Case{50, 50, 3}, Case{50, 50, 1}, Case{100, 60, 5}, Case{30, 90, 4}, Case{40, 40, 8}}) {
    INFO(k.w << " x " << k.h << " m, " << k.n << " agents");
    const Scenario s = test::with(base, {"area.width=" + std::to_string(k.w), "area.height=" + std::to_string(k.h),
                                         "agents.count=" + std::to_string(k.n)});
    const Grid g(s.area.width, s.area.height, s.sensing_radius);
    const StepCosts c(g, s.motion);
    for (int init = 0; init < 3; ++init) {
      const std::vector<Vec2> starts = initial_positions(s, s.seed, static_cast<std::uint64_t>(init));
      const std::vector<char> all(starts.size(), 1);
      const RoutePlan p = plan_routes(g, c, starts, {});
      check_plan(g, p, starts, all);
      for (std::size_t a = 0; a < starts.size(); ++a) CHECK(p.ticks[a] == route_ticks(g, c, starts[a], p.routes[a]));
      const RoutePlan again = plan_routes(g, c, starts, all);
      CHECK(again.routes == p.routes);
      // The search starts from the sweep's regions along their boustrophedons: never worse.
      const Division d = divide_area(g, starts, all);
      long sweep_makespan = 0;
      for (std::size_t a = 0; a < starts.size(); ++a) {
        std::vector<int> region;
        for (int cell = 0; cell < g.cells(); ++cell)
          if (d.owner[static_cast<std::size_t>(cell)] == static_cast<int>(a)) region.push_back(cell);
        std::vector<int> r{g.index(g.nearest(starts[a]))};
        for (const Cell& x : boustrophedon(g, region, g.nearest(starts[a])))
          if (g.index(x) != r.front()) r.push_back(g.index(x));
        sweep_makespan = std::max(sweep_makespan, route_ticks(g, c, starts[a], r));
      }
      CHECK(p.makespan() <= sweep_makespan);
    }
  }
}

TEST_CASE("a lone UAV flies its route in the time the plan priced (within 1 %)", "[route]") {
  const Scenario s = test::with(test::paper(50), {"agents.count=1", "episode.timeout_factor=3"});
  Engine e(s, Algorithm::Route);
  const StepCosts c(e.grid(), s.motion);
  for (int init = 0; init < 5; ++init) {
    const auto starts = initial_positions(s, s.seed, static_cast<std::uint64_t>(init));
    const EpisodeResult r = e.run(starts);
    REQUIRE(r.covered);
    const double planned = plan_routes(e.grid(), c, starts, {}).makespan() * s.motion.dt + s.episode.init_time;
    INFO("init " << init << ": planned " << planned << " s, flown " << r.T << " s");
    CHECK(std::abs(r.T - planned) <= 0.01 * planned);
  }
}

TEST_CASE("route re-plans a lost UAV's cells among the living, alike in every agent, and still covers the area",
          "[route][faults]") {
  const Scenario s = load_scenario(test::source_dir() + "/scenarios/faults/agent-loss.yaml", {});
  for (const char* rc : {"50", "10"}) {
    INFO("r_c = " << rc);
    const Scenario t = test::with(s, {std::string("comm.radius=") + rc});
    Engine e(t, Algorithm::Route);
    const EpisodeResult r = e.run(initial_positions(t, t.seed, 0));
    CHECK(r.covered);
    REQUIRE(r.lost_agents.size() == 1);
    CHECK(r.lost_agents[0].agent == 1);
    auto& p0 = dynamic_cast<RoutePolicy&>(e.policy(0));
    auto& p2 = dynamic_cast<RoutePolicy&>(e.policy(2));
    CHECK(p0.replans() == 1);
    CHECK(p2.replans() == 1);
    CHECK(p0.plan_in_use().routes == p2.plan_in_use().routes);
    CHECK(p0.plan_in_use().routes[1].empty());
    check_plan(e.grid(), p0.plan_in_use(), initial_positions(t, t.seed, 0), {1, 0, 1});
  }
  const Grid g(50, 50, 4.5);
  const StepCosts c(g, s.motion);
  const auto starts = initial_positions(s, s.seed, 0);
  const RoutePlan base = plan_routes(g, c, starts, {});
  CHECK_THROWS_AS(replan_routes(g, c, base, starts, {0, 0, 0}), std::invalid_argument);
}

TEST_CASE("route meets issue 25's goal on the paper's area: T at most 1.10 T_min over the first 20 initial conditions",
          "[route]") {
  // The whole 100 are in docs/results.md (scenarios/batches/baseline.yaml); 20 keep the test short.
  const Scenario s = load_scenario(test::source_dir() + "/scenarios/paper/rc50.yaml", {});
  Engine e(s, Algorithm::Route);
  const EvalResult ev = evaluate(e, s.seed, 20);
  CHECK(ev.covered_fraction == 1.0);
  CHECK(ev.T_mean <= 1.10 * ev.runs.front().T_min);
  Engine sweep(s, Algorithm::Sweep);
  CHECK(ev.T_mean < evaluate(sweep, s.seed, 20).T_mean - 10);
}
