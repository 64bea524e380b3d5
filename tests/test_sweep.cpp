// The classical baseline --algo sweep (sweep.h; not part of the thesis): the division into
// balanced connected regions, the boustrophedon paths, coverage of any area, re-division
// when a UAV is lost, and its refusal where only a learner makes sense.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <set>

#include "helpers.h"
#include "uavcov/engine.h"
#include "uavcov/eval.h"
#include "uavcov/rng.h"
#include "uavcov/sweep.h"

using namespace uavcov;

namespace {
std::vector<Vec2> random_starts(Rng& rng, const Grid& g, int n) {
  std::vector<Vec2> s;
  for (int i = 0; i < n; ++i) s.emplace_back(rng.uniform() * g.width(), rng.uniform() * g.height());
  return s;
}

// Every cell owned by a living agent, every living region connected and not empty.
void check_division(const Grid& g, const Division& d, const std::vector<char>& alive) {
  const int n = static_cast<int>(alive.size());
  for (int c = 0; c < g.cells(); ++c) {
    const int o = d.owner[static_cast<std::size_t>(c)];
    REQUIRE(o >= 0);
    REQUIRE(o < n);
    REQUIRE(alive[static_cast<std::size_t>(o)]);
  }
  for (int a = 0; a < n; ++a) {
    if (!alive[static_cast<std::size_t>(a)] || d.seeds[static_cast<std::size_t>(a)] < 0) continue;
    CHECK(std::count(d.owner.begin(), d.owner.end(), a) > 0);
    CHECK(region_connected(g, d, a));
  }
}
}  // namespace

TEST_CASE("the sweep division gives every cell to one agent, in connected regions within a few cells of equal", "[sweep]") {
  Rng rng(11);
  int worst_spread = 0, exact = 0, trials = 0;
  for (int trial = 0; trial < 300; ++trial) {
    // Areas from a corridor to a square, 1 to 12 agents.
    const double w = 10 + rng.uniform() * 110, h = 10 + rng.uniform() * 60;
    const Grid g(w, h, 4.5);
    const int n = 1 + static_cast<int>(rng.below(12));
    if (n > g.cells()) continue;
    INFO("trial " << trial << ": " << g.rows() << " x " << g.cols() << ", " << n << " agents");
    const std::vector<Vec2> starts = random_starts(rng, g, n);
    const std::vector<char> alive(static_cast<std::size_t>(n), 1);
    const Division d = divide_area(g, starts, alive);
    check_division(g, d, alive);
    const auto sizes = region_sizes(d, n);
    const int spread = *std::max_element(sizes.begin(), sizes.end()) - *std::min_element(sizes.begin(), sizes.end());
    worst_spread = std::max(worst_spread, spread);
    // Balance: the largest and the smallest region within three cells of each other (one is
    // the rounding; the rest a region that can only give cells it cannot lose).
    CHECK(spread <= 3);
    exact += spread <= 1;
    ++trials;
    // Deterministic: the same inputs, the same division.
    CHECK(divide_area(g, starts, alive).owner == d.owner);
  }
  // The paper's 8 x 8 map among 3: 21, 21, 22 cells for the 100 initial conditions of seed 1.
  const Scenario s = test::paper(50);
  const Grid g(s.area.width, s.area.height, s.sensing_radius);
  for (int k = 0; k < 100; ++k) {
    const auto sizes = region_sizes(divide_area(g, initial_positions(s, s.seed, k), {1, 1, 1}), 3);
    CHECK(*std::max_element(sizes.begin(), sizes.end()) - *std::min_element(sizes.begin(), sizes.end()) <= 1);
  }
  CHECK(exact >= trials * 9 / 10);
  WARN("random divisions: " << exact << " of " << trials << " within one cell, the largest spread " << worst_spread
                            << " cells");
}

TEST_CASE("a lost agent's region goes to the living, and theirs stay theirs", "[sweep][faults]") {
  Rng rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    const Grid g(20 + rng.uniform() * 80, 20 + rng.uniform() * 80, 4.5);
    const int n = 2 + static_cast<int>(rng.below(8));
    const std::vector<char> everyone(static_cast<std::size_t>(n), 1);
    const Division base = divide_area(g, random_starts(rng, g, n), everyone);
    std::vector<char> alive = everyone;
    const int lost = 1 + static_cast<int>(rng.below(static_cast<std::uint64_t>(n - 1)));
    for (int k = 0; k < lost; ++k) alive[rng.below(static_cast<std::uint64_t>(n))] = 0;
    if (std::count(alive.begin(), alive.end(), 1) == 0) alive[0] = 1;
    const Division d = redivide_area(g, base, alive);
    check_division(g, d, alive);
    for (int c = 0; c < g.cells(); ++c) {
      const int was = base.owner[static_cast<std::size_t>(c)];
      if (alive[static_cast<std::size_t>(was)]) CHECK(d.owner[static_cast<std::size_t>(c)] == was);
    }
  }
  CHECK_THROWS_AS(redivide_area(Grid(50, 50, 4.5), divide_area(Grid(50, 50, 4.5), {Vec2(1, 1)}, {1}), {0}),
                  std::invalid_argument);
}

TEST_CASE("a boustrophedon path visits each cell of its region once, in lanes of adjacent cells", "[sweep]") {
  const Grid g(50, 50, 4.5);  // 8 x 8
  std::vector<int> all(static_cast<std::size_t>(g.cells()));
  for (int c = 0; c < g.cells(); ++c) all[static_cast<std::size_t>(c)] = c;
  for (Cell from : {Cell{0, 0}, Cell{7, 7}, Cell{0, 7}, Cell{4, 3}}) {
    const auto path = boustrophedon(g, all, from);
    REQUIRE(path.size() == 64);
    std::set<int> seen;
    for (const Cell& c : path) seen.insert(g.index(c));
    CHECK(seen.size() == 64);
    for (std::size_t k = 1; k < path.size(); ++k)  // a full rectangle: every step to an adjacent cell
      CHECK(std::max(std::abs(path[k].row - path[k - 1].row), std::abs(path[k].col - path[k - 1].col)) == 1);
    // It starts at the corner nearest to `from`.
    CHECK(std::max(std::abs(path[0].row - from.row), std::abs(path[0].col - from.col)) <=
          std::max(std::min(from.row, 7 - from.row), std::min(from.col, 7 - from.col)));
  }
  // An L-shaped region: every cell once.
  std::vector<int> l;
  for (int c = 0; c < g.cells(); ++c)
    if (g.cell(c).row >= 5 || g.cell(c).col <= 1) l.push_back(c);
  const auto path = boustrophedon(g, l, Cell{0, 0});
  std::set<int> seen;
  for (const Cell& c : path) seen.insert(g.index(c));
  CHECK(seen == std::set<int>(l.begin(), l.end()));
  CHECK(path.size() == l.size());
}

TEST_CASE("sweep covers every area it is given, deterministically", "[sweep]") {
  struct Case {
    double w, h;
    int n;
    double rc;
  };
  // One agent needs the time-out factor: the thesis' time-out, N T_min, is then T_min itself.
  // (In an area much smaller than the repulsion's reach, 7 m, agents hover in each other's
  // way and any algorithm times out: docs/readings.md 9.)
  for (const Case& k : {Case{50, 50, 3, 50}, Case{50, 50, 3, 10}, Case{50, 50, 1, 10}, Case{120, 40, 5, 20},
                        Case{30, 90, 4, 10}, Case{100, 100, 10, 30}, Case{30, 30, 8, 10}, Case{200, 30, 6, 10}}) {
    INFO(k.w << " x " << k.h << " m, " << k.n << " agents, r_c = " << k.rc);
    const Scenario s = test::with(test::paper(50), {"area.width=" + std::to_string(k.w), "area.height=" + std::to_string(k.h),
                                                     "agents.count=" + std::to_string(k.n),
                                                     "comm.radius=" + std::to_string(k.rc), "episode.timeout_factor=3"});
    Engine e(s, Algorithm::Sweep);
    const EvalResult ev = evaluate(e, s.seed, 20);
    CHECK(ev.covered_fraction == 1.0);
    for (const auto& r : ev.runs) CHECK(r.T >= r.T_min);
    Engine again(s, Algorithm::Sweep);
    CHECK(again.run(initial_positions(s, s.seed, 3)).hash == ev.runs[3].hash);
  }
}

TEST_CASE("sweep decides through the decision interface: steps to adjacent γ points along its own region's path",
          "[sweep]") {
  const Scenario s = test::paper(50);
  Engine e(s, Algorithm::Sweep);
  EpisodeOptions opt;
  opt.trajectory = true;
  const EpisodeResult r = e.run(initial_positions(s, s.seed, 0), opt);
  REQUIRE(r.covered);
  for (const auto& a : r.agents)
    for (std::size_t k = 1; k < a.visits.size(); ++k) {
      const Cell p = a.visits[k - 1].cell, c = a.visits[k].cell;
      CHECK(std::max(std::abs(p.row - c.row), std::abs(p.col - c.col)) <= 1);
    }
  // Each agent's path is its region in the division every agent computed alike.
  const auto& d0 = dynamic_cast<SweepPolicy&>(e.policy(0)).division();
  for (int i = 0; i < 3; ++i) {
    auto& p = dynamic_cast<SweepPolicy&>(e.policy(i));
    CHECK(p.division().owner == d0.owner);
    CHECK(p.redivisions() == 0);
    std::set<int> path, region;
    for (const Cell& c : p.path()) path.insert(e.grid().index(c));
    for (int c = 0; c < e.grid().cells(); ++c)
      if (d0.owner[static_cast<std::size_t>(c)] == i) region.insert(c);
    CHECK(path == region);
  }
}

TEST_CASE("sweep re-divides a lost UAV's region among the living and still covers the area", "[sweep][faults]") {
  const Scenario s = load_scenario(test::source_dir() + "/scenarios/faults/agent-loss.yaml", {});
  for (const char* rc : {"50", "10"}) {
    INFO("r_c = " << rc);
    const Scenario t = test::with(s, {std::string("comm.radius=") + rc});
    Engine e(t, Algorithm::Sweep);
    const EpisodeResult r = e.run(initial_positions(t, t.seed, 0));
    CHECK(r.covered);
    REQUIRE(r.lost_agents.size() == 1);
    CHECK(r.lost_agents[0].agent == 1);
    for (int i : {0, 2}) {
      auto& p = dynamic_cast<SweepPolicy&>(e.policy(i));
      CHECK(p.redivisions() == 1);
      for (int o : p.division().owner) CHECK(o != 1);
    }
    // Both living agents hold the same division.
    CHECK(dynamic_cast<SweepPolicy&>(e.policy(0)).division().owner ==
          dynamic_cast<SweepPolicy&>(e.policy(2)).division().owner);
  }
}

TEST_CASE("sweep does not learn: train, eval --trained and learning modes refuse it, naming why", "[sweep][cli][bad-input]") {
  CHECK_THROWS_WITH(parse_learning_algorithm("sweep", "train"),
                    Catch::Contains("train: --algo sweep is a planner that does not learn"));
  CHECK(parse_learning_algorithm("mcq", "train") == Algorithm::Mcq);
  const std::string bin = UAVCOV_BIN;
  for (const std::string cmd : {" train --algo sweep", " eval --algo sweep --trained --inits 1",
                                " launch --algo sweep --train --domain 1"}) {
    const auto o = test::shell(bin + cmd + " 2>&1");
    INFO(cmd << ": " << o.out);
    CHECK(o.status == 2);
    CHECK(o.out.find("--algo sweep is a planner that does not learn") != std::string::npos);
  }
}
