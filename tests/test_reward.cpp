#include <catch2/catch.hpp>
#include <cmath>

#include "uavcov/reward.h"

using namespace uavcov;

TEST_CASE("step reward (4.6)", "[reward]") {
  RewardConfig c;
  for (int a : {1, 2, 4, 6, 8}) CHECK(step_reward(c, a, 0) == 0.0);
  for (int a : {3, 5, 7, 9}) CHECK(step_reward(c, a, 0) == -0.3);
  CHECK(step_reward(c, 2, 1) == Approx(-0.2));              // k_r = 1: -0.2 e^0
  CHECK(step_reward(c, 3, 1) == Approx(-0.2));              // repeats ignore the direction
  CHECK(step_reward(c, 2, 2) == Approx(-0.2 * std::exp(1.0)));
  c.c_r = 0.5;
  CHECK(step_reward(c, 8, 3) == Approx(-0.2 * std::exp(1.0)));  // 0.5 * (3 - 1)
}

TEST_CASE("episodic reward R(T) (4.7) at its branch points", "[reward]") {
  RewardConfig c;  // r_ref 64, c1_T 1.30, c2_T 1.07
  const double tmin = 131.25;
  const double lo = 1.07 * tmin, hi = 1.30 * tmin;  // 140.4375, 170.625
  CHECK(episodic_reward(c, 100.0, tmin) == 64.0);
  CHECK(episodic_reward(c, lo, tmin) == 64.0);            // T <= c2_T T_min (docs/readings.md 17)
  CHECK(episodic_reward(c, (lo + hi) / 2, tmin) == Approx(32.0));
  // A quarter of the way: 32 (1 + cos(π/4)).
  CHECK(episodic_reward(c, lo + (hi - lo) / 4, tmin) == Approx(32 * (1 + std::sqrt(0.5))));
  CHECK(episodic_reward(c, hi, tmin) == Approx(0.0).margin(1e-12));  // cos(π) at c1_T T_min
  CHECK(episodic_reward(c, hi + 0.5, tmin) == 0.0);
  CHECK(episodic_reward(c, 1e6, tmin) == 0.0);
  // Just above the lower branch point the ramp starts at r_ref and decreases.
  CHECK(episodic_reward(c, lo + 1e-9, tmin) == Approx(64.0));
  CHECK(episodic_reward(c, lo + 1, tmin) < episodic_reward(c, lo + 0.5, tmin));
}
