#include <catch2/catch.hpp>

#include "helpers.h"
#include "uavcov/engine.h"
#include "uavcov/eval.h"
#include "uavcov/world.h"

#include <cmath>

using namespace uavcov;

namespace {
// Runs decision rounds for one tick with the given brains, as the engine does.
void settle(World& w, std::vector<Brain>& brains) {
  for (const std::vector<DecisionTask>* tasks = &w.decision_tasks();;) {
    for (const auto& t : *tasks) {
      const Decision d = brains[t.agent].decide(t.request);
      w.submit(t.agent, d, brains[t.agent].map());
    }
    tasks = &w.arbitrate();
    if (tasks->empty()) break;
  }
}

std::vector<Brain> make_brains(const Grid& g, const World& w, int n) {
  std::vector<Brain> b;
  for (int i = 0; i < n; ++i) {
    b.emplace_back(g, i, make_untrained_policy(Algorithm::Miq, TieBreak::LowestAction, g, i));
    b.back().reset(w.current(i));
  }
  return b;
}
}  // namespace

TEST_CASE("the world starts each agent on its closest γ point and detects the reach (4.5)", "[world]") {
  const Scenario s = test::with(Scenario{}, {"agents.count=2"});
  const Grid g(50, 50, 4.5);
  World w(s, g);
  w.reset({Vec2(3.2, 46.9), Vec2(40, 20)});
  CHECK(w.current(0) == Cell{0, 0});
  CHECK(w.next(1) == Cell{4, 6});
  w.sense();
  // (3.2, 46.9) is 0.079 m from (3.125, 46.875) < ε = 0.2: reached at tick 0.
  REQUIRE(w.reached() == std::vector<int>{0});
  CHECK(w.coverings(Cell{0, 0}) == 1);
  CHECK(w.covered_cells() == 1);
  CHECK(w.visits(0).size() == 1);
  CHECK(w.neighbours(0) == std::vector<int>{1});  // 45.6 m apart, r_c = 50 m
}

TEST_CASE("two neighbours choosing the same point: the closer keeps it / the other re-plans", "[world][conflict]") {
  // Both start in cell (0, 0), 1.6 m apart, within r_c: a conflict at tick 0.
  for (const char* rule : {"closer", "lower_id"}) {
    const Scenario s = test::with(Scenario{}, {"agents.count=2", std::string("decision.conflict_rule=") + rule});
    const Grid g(50, 50, 4.5);
    World w(s, g);
    w.reset({Vec2(1.0, 48.0), Vec2(2.5, 47.5)});  // agent 1 is closer to (3.125, 46.875)
    auto brains = make_brains(g, w, 2);
    REQUIRE(w.next(0) == w.next(1));
    w.sense();
    settle(w, brains);
    CHECK(w.next(0) != w.next(1));
    CHECK(w.conflicts() == 1);
    if (std::string(rule) == "closer") {
      CHECK(w.next(1) == Cell{0, 0});
      CHECK(w.next(0) == Cell{0, 1});  // from state (0,0): A' = {2, 8, 9}, MI-Q takes 2
    } else {
      CHECK(w.next(0) == Cell{0, 0});
      CHECK(w.next(1) == Cell{0, 1});
    }
  }
}

TEST_CASE("a conflict discovered late makes one agent re-plan once they can talk", "[world][conflict]") {
  // r_c = 3 m: the two agents heading for (3.125, 46.875) from 5.2 m apart cannot talk at
  // first; they can once both are about 1.5 m from it, before either reaches it.
  const Scenario s = test::with(Scenario{}, {"agents.count=2", "comm.radius=3"});
  const Grid g(50, 50, 4.5);
  World w(s, g);
  w.reset({Vec2(1.2, 48.6), Vec2(5.0, 45.0)});
  auto brains = make_brains(g, w, 2);
  bool talked = false;
  int ticks = 0;
  for (; ticks < 200 && !talked; ++ticks) {
    w.sense();
    const bool linked = !w.neighbours(0).empty();
    if (!linked) REQUIRE(w.next(0) == w.next(1));  // nobody knows yet
    settle(w, brains);
    if (linked) {
      talked = true;
      CHECK(w.next(0) != w.next(1));
      CHECK(w.conflicts() >= 1);
    }
    w.integrate();
  }
  CHECK(talked);
  CHECK(ticks > 1);
}

TEST_CASE("neighbours never keep the same next γ point after a tick's decisions", "[world][conflict][property]") {
  for (int rc : {10, 20, 50}) {
    for (const char* algo : {"miq", "mcq"}) {
      Engine e(test::paper(rc), parse_algorithm(algo));
      long pairs = 0;
      EpisodeOptions opt;
      opt.on_tick = [&](const World& w) {
        for (int i = 0; i < w.agents(); ++i)
          for (int j : w.neighbours(i)) {
            ++pairs;
            REQUIRE(w.next(i) != w.next(j));
          }
      };
      for (int k = 0; k < 30; ++k) e.run(initial_positions(e.scenario(), 1, static_cast<std::uint64_t>(k)), opt);
      CHECK(pairs > 0);
    }
  }
}

TEST_CASE("a large fleet's neighbour sets and minimum separation, found through buckets, are every pair's", "[world]") {
  // 100 UAVs (above World::kAllPairsUpTo): the bucket search of sense() against all pairs.
  for (const char* rc : {"10", "50"}) {
    const Scenario s = test::with(test::paper(50), {"agents.count=100", "area.width=300", "area.height=300",
                                                    std::string("comm.radius=") + rc});
    REQUIRE(s.agents.count > World::kAllPairsUpTo);
    Engine e(s, Algorithm::Miq);
    double min_d2 = INFINITY;
    int ticks = 0, mismatches = 0;
    EpisodeOptions opt;
    opt.on_tick = [&](const World& w) {
      const auto& p = w.positions();
      for (int i = 0; i < w.agents(); ++i) {
        std::vector<int> want;
        for (int j = 0; j < w.agents(); ++j) {
          if (j == i) continue;
          const double d2 = (p[j] - p[i]).squaredNorm();
          if (d2 <= s.comm_radius * s.comm_radius) want.push_back(j);
        }
        mismatches += w.neighbours(i) != want;
      }
      ++ticks;
    };
    opt.trajectory = true;  // every tick's positions, the last one's too
    const EpisodeResult r = e.run(initial_positions(s, s.seed, 0), opt);
    const int n = s.agents.count;
    for (std::size_t t = 0; t < r.positions.size(); t += static_cast<std::size_t>(n))
      for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j)
          min_d2 = std::min(min_d2, (r.positions[t + static_cast<std::size_t>(j)] - r.positions[t + static_cast<std::size_t>(i)]).squaredNorm());
    INFO("r_c = " << rc << ", " << ticks << " ticks");
    CHECK(mismatches == 0);
    CHECK(r.min_separation == std::sqrt(min_d2));
  }
}
