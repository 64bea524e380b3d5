#include <catch2/catch.hpp>
#include <set>

#include "helpers.h"
#include "uavcov/engine.h"
#include "uavcov/eval.h"

using namespace uavcov;

// The safety distance the motion model as written keeps (docs/readings.md 8, docs/model.md): over
// the 1,200 episodes below (6 r_c x 100 initial conditions x 2 algorithms) the smallest
// separation is 0.08 m (MC-Q, r_c = 10 m), so the model does not keep a physical safety margin; this bound
// asserts that two agents never pass through each other. Near misses are reported.
constexpr double kSafetyDistance = 0.05;

TEST_CASE("paper scenario: 8 x 8 map / T_min = 131.25 s / full coverage", "[engine]") {
  Engine e(test::paper(50), Algorithm::Miq);
  CHECK(e.grid().rows() == 8);
  CHECK(e.grid().cols() == 8);
  const EpisodeResult r = e.run(initial_positions(e.scenario(), 1, 0));
  CHECK(r.T_min == Approx(131.25));
  CHECK(r.covered);
  CHECK(r.T >= r.T_min);
  CHECK(r.T == Approx((r.ticks - 1) * 0.5));
  int visited = 0;
  std::set<int> cells;
  for (const auto& a : r.agents)
    for (const auto& v : a.visits) {
      ++visited;
      cells.insert(e.grid().index(v.cell));
    }
  CHECK(cells.size() == 64);
  CHECK(visited == 64 + r.repeat_visits);
}

TEST_CASE("property: 100 initial conditions at every r_c cover the area within bounds", "[engine][property]") {
  for (int rc : {10, 20, 30, 40, 50, 60}) {
    for (Algorithm algo : {Algorithm::Miq, Algorithm::Mcq}) {
      Engine e(test::paper(rc), algo);
      const EvalResult ev = evaluate(e, 1, 100);
      INFO("r_c = " << rc << ", " << algorithm_name(algo));
      for (std::size_t k = 0; k < ev.runs.size(); ++k) {
        const EpisodeResult& r = ev.runs[k];
        INFO("initial condition " << k);
        REQUIRE(r.covered);
        REQUIRE(r.T >= r.T_min);
        REQUIRE(r.T <= 3 * r.T_min);
        REQUIRE(r.min_separation > kSafetyDistance);
        REQUIRE(r.unresolved_conflicts == 0);
      }
      CHECK(ev.covered_fraction == 1.0);
    }
  }
}

TEST_CASE("same scenario and seed give the same trajectory hash, other seeds do not", "[engine][determinism]") {
  const Scenario s = test::paper(20);
  Engine a(s, Algorithm::Mcq), b(s, Algorithm::Mcq);
  std::set<std::uint64_t> hashes;
  for (std::uint64_t k = 0; k < 20; ++k) {
    const auto starts = initial_positions(s, 7, k);
    const EpisodeResult r1 = a.run(starts);
    const EpisodeResult r2 = b.run(starts);
    const EpisodeResult r3 = a.run(starts);  // an engine reused after other episodes
    EpisodeOptions full;
    full.trajectory = full.coverage_curve = true;
    const EpisodeResult r4 = b.run(starts, full);  // recording changes nothing
    REQUIRE(r1.hash == r2.hash);
    REQUIRE(r1.hash == r3.hash);
    REQUIRE(r1.hash == r4.hash);
    REQUIRE(r1.T == r4.T);
    hashes.insert(r1.hash);
  }
  CHECK(hashes.size() == 20);
  CHECK(initial_positions(s, 7, 3) == initial_positions(s, 7, 3));
  CHECK(initial_positions(s, 7, 3) != initial_positions(s, 8, 3));
}

TEST_CASE("random starts lie in the area and keep their separation", "[engine]") {
  const Scenario s = test::with(Scenario{}, {"agents.count=30", "agents.min_start_separation=4"});
  for (std::uint64_t k = 0; k < 50; ++k) {
    const auto p = initial_positions(s, 3, k);
    REQUIRE(p.size() == 30);
    for (std::size_t i = 0; i < p.size(); ++i) {
      REQUIRE((p[i].x() >= 0 && p[i].x() <= 50 && p[i].y() >= 0 && p[i].y() <= 50));
      for (std::size_t j = 0; j < i; ++j) REQUIRE((p[i] - p[j]).norm() >= 4);
    }
  }
}

TEST_CASE("the covered-area curve (Fig. 6.2) grows to the whole area", "[engine]") {
  Engine e(test::paper(50), Algorithm::Miq);
  EpisodeOptions opt;
  opt.trajectory = opt.coverage_curve = true;
  const EpisodeResult r = e.run(initial_positions(e.scenario(), 1, 0), opt);
  REQUIRE(r.covered_area.size() == static_cast<std::size_t>(r.ticks));
  REQUIRE(r.positions.size() == static_cast<std::size_t>(r.ticks) * 3);
  for (std::size_t t = 1; t < r.covered_area.size(); ++t) REQUIRE(r.covered_area[t] >= r.covered_area[t - 1]);
  // One disc of r_s = 4.5 m at the start: at most 3 * π 4.5^2 m^2.
  CHECK(r.covered_area.front() <= 3 * 3.1416 * 4.5 * 4.5 + 1);
  // Every γ point reached within ε: nearly all of the 2500 m^2 is seen.
  CHECK(r.covered_area.back() >= 0.98 * 2500);
  CHECK(r.covered_area.back() <= 2500);
}

TEST_CASE("coverage recorder counts squares inside the disc exactly", "[engine]") {
  CoverageRecorder c(10, 10, 1.0, 1.0);
  c.add(Vec2(5, 5));  // centres at (x.5, y.5): the 4 around (5, 5) are 0.707 m away
  CHECK(c.covered() == 4);
  c.add(Vec2(5, 5));
  CHECK(c.covered() == 4);
  c.add(Vec2(0.5, 0.5));  // its own square only (neighbours are exactly 1 m away: inside)
  CHECK(c.covered() == 4 + 3);
}

TEST_CASE("the time-out ends an episode uncovered with R = 0", "[engine][timeout]") {
  // timeout_factor 0.3: T > 0.3 N T_min = 118.1 s stops the episode, below T_min itself.
  const Scenario s = test::with(test::paper(50), {"episode.timeout_factor=0.3"});
  Engine e(s, Algorithm::Miq);
  const EpisodeResult r = e.run(initial_positions(s, s.seed, 0));
  CHECK_FALSE(r.covered);
  CHECK(r.R == 0.0);
  CHECK(r.T > 0.3 * 3 * r.T_min);
  CHECK(r.T == Approx(0.3 * 3 * r.T_min).margin(s.motion.dt));
  CHECK(r.ticks == static_cast<int>(r.T / s.motion.dt) + 1);
  std::set<int> cells;
  for (const auto& a : r.agents)
    for (const Visit& v : a.visits) cells.insert(e.grid().index(v.cell));
  CHECK(cells.size() < 64);
}

TEST_CASE("a diverging motion model is refused, never reported", "[engine][bad-input]") {
  // No speed limit, huge gains and a long step: positions grow without bound within ticks.
  const Scenario s = test::with(test::paper(50), {"motion.speed_limit=none", "motion.c1_gamma=100", "motion.dt=5",
                                                  "episode.timeout_factor=100"});
  Engine e(s, Algorithm::Miq);
  CHECK_THROWS_AS(e.run(initial_positions(s, s.seed, 0)), SimulationError);
  CHECK_THROWS_WITH(e.run(initial_positions(s, s.seed, 0)),
                    Catch::Matchers::Contains("position or velocity is not a finite number"));
}
