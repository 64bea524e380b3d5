// The safety layer (safety.*; not part of the thesis): the filter's guarantee on random and
// adversarial configurations, its effect over the paper's initial conditions, and that it
// is off by default.
#include <catch2/catch.hpp>

#include <cmath>

#include "helpers.h"
#include "uavcov/eval.h"
#include "uavcov/rng.h"
#include "uavcov/safety.h"

using namespace uavcov;

namespace {
// Steps p and v once with w the way the motion model does.
void step(std::vector<Vec2>& p, std::vector<Vec2>& v, const std::vector<Vec2>& w, double dt) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    p[i] += 0.5 * (v[i] + w[i]) * dt;
    v[i] = w[i];
  }
}
double min_distance(const std::vector<Vec2>& p) {
  double m = INFINITY;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) m = std::min(m, (p[i] - p[j]).norm());
  return m;
}
}  // namespace

TEST_CASE("the safety filter keeps every pair apart, whatever the commanded velocities", "[safety]") {
  const double d = 1.0, vmax = 1.0, dt = 0.5;
  SafetyFilter f(d, vmax, dt);
  Rng rng(7);
  for (int trial = 0; trial < 300; ++trial) {
    // Up to 40 agents crowded into a small square, at least d apart, with random velocities
    // and commands that send them at each other.
    const int n = 2 + static_cast<int>(rng.below(39));
    const double side = 2.0 + rng.uniform() * 10.0;
    std::vector<Vec2> p, v, w;
    while (static_cast<int>(p.size()) < n) {
      const Vec2 q(rng.uniform(0, side), rng.uniform(0, side));
      bool ok = true;
      for (const Vec2& o : p) ok = ok && (q - o).norm() >= d;
      if (ok) p.push_back(q);
      if (p.size() < static_cast<std::size_t>(n) && rng.uniform() < 0.002) break;  // the square is full
    }
    const Vec2 centre(side / 2, side / 2);
    for (const Vec2& q : p) {
      const double a = rng.uniform(0, 2 * M_PI), s = rng.uniform(0, vmax);
      v.push_back(Vec2(std::cos(a), std::sin(a)) * s);
      Vec2 c = centre - q;  // towards the middle at full speed
      w.push_back(c.norm() > 0 ? Vec2(c / c.norm() * vmax) : Vec2(vmax, 0));
    }
    const std::vector<char> alive(p.size(), 1);
    for (int tick = 0; tick < 20; ++tick) {
      f.apply(p, v, w, alive);
      for (const Vec2& x : w) REQUIRE(x.norm() <= vmax * (1 + 1e-12));
      step(p, v, w, dt);
      INFO("trial " << trial << " tick " << tick << " agents " << p.size());
      REQUIRE(min_distance(p) >= d - 1e-9);
      for (std::size_t i = 0; i < p.size(); ++i) {  // the same commands again
        const Vec2 c = centre - p[i];
        w[i] = c.norm() > 1e-9 ? Vec2(c / c.norm() * vmax) : Vec2(0, 0);
      }
    }
  }
  CHECK(f.fallbacks() > 0);  // crowds this dense need the exact fallback: it was exercised
}

TEST_CASE("the safety filter leaves velocities alone when no pair can come closer than the separation", "[safety]") {
  SafetyFilter f(1.0, 1.0, 0.5);
  std::vector<Vec2> p = {Vec2(0, 0), Vec2(2.1, 0), Vec2(0, 5)}, v = {Vec2(1, 0), Vec2(-1, 0), Vec2(0, 1)};
  std::vector<Vec2> w = v;  // they close 1 m in this tick: from 2.1 m to 1.1 m
  CHECK(f.apply(p, v, w, {1, 1, 1}) == 0);
  CHECK(w == v);
  std::vector<Vec2> w2 = {Vec2(1, 0), Vec2(-1, 0), Vec2(0, 1)};
  p[1] = Vec2(1.9, 0);  // now they would end 0.9 m apart: both are slowed, symmetrically
  CHECK(f.apply(p, v, w2, {1, 1, 1}) == 2);
  CHECK(w2[0].x() == Approx(-w2[1].x()));
  CHECK(w2[2] == Vec2(0, 1));
  step(p, v, w2, 0.5);
  CHECK((p[0] - p[1]).norm() >= 1.0 - 1e-9);
  // A dead agent is no obstacle and does not move.
  std::vector<Vec2> w3 = {Vec2(1, 0), Vec2(-1, 0), Vec2(0, 1)};
  p = {Vec2(0, 0), Vec2(1.9, 0), Vec2(0, 5)};
  v = {Vec2(1, 0), Vec2(-1, 0), Vec2(0, 1)};
  CHECK(f.apply(p, v, w3, {1, 0, 1}) == 0);
}

TEST_CASE("with safety.enabled no two UAVs come within safety.min_separation, in any of 100 episodes", "[safety]") {
  for (const char* algo : {"miq", "mcq"}) {
    INFO(algo);
    Scenario off = test::paper(50);
    Scenario on = load_scenario(test::paper_file(50), {"safety.enabled=true", "safety.min_separation=1"});
    Engine e_off(off, algo[1] == 'i' ? Algorithm::Miq : Algorithm::Mcq);
    Engine e_on(on, algo[1] == 'i' ? Algorithm::Miq : Algorithm::Mcq);
    const EvalResult a = evaluate(e_off, off.seed, 100), b = evaluate(e_on, on.seed, 100);
    if (algo[1] == 'i') CHECK(a.min_separation < 1.0);  // without it they do come closer (0.27 m)
    CHECK(b.min_separation >= 1.0 - 1e-9);
    CHECK(b.covered_fraction == 1.0);
    // Off is the thesis' model: the default scenario's hash is that of a scenario without the key.
    CHECK(scenario_hash(off) == scenario_hash(load_scenario(test::paper_file(50), {"safety.min_separation=3"})));
    CHECK(scenario_hash(off) != scenario_hash(on));
  }
}

TEST_CASE("the safety layer needs the clamped speed its guarantee rests on", "[safety][scenario]") {
  CHECK_THROWS_WITH(load_scenario(test::paper_file(50), {"safety.enabled=true", "motion.speed_limit=none"}),
                    Catch::Matchers::Contains("key 'safety.enabled': true needs motion.speed_limit: clamp"));
}
