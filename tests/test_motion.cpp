#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>

#include "uavcov/motion.h"

using namespace uavcov;

TEST_CASE("bump function (3.9) at its three branches", "[motion]") {
  const double h = 0.1;
  CHECK(bump(0.0, h) == 1.0);
  CHECK(bump(0.05, h) == 1.0);
  CHECK(bump(0.1, h) == 1.0);  // x = h: cos(0)
  // x = 0.55: (x - h) / (1 - h) = 0.5, 0.5 (1 + cos(π/2)) = 0.5.
  CHECK(bump(0.55, h) == Approx(0.5));
  // x = 0.325: (x - h) / (1 - h) = 0.25, 0.5 (1 + cos(π/4)) = 0.853553.
  CHECK(bump(0.325, h) == Approx(0.5 * (1 + std::sqrt(0.5))));
  CHECK(bump(1.0, h) == 0.0);
  CHECK(bump(3.0, h) == 0.0);
  CHECK(bump(-0.1, h) == 0.0);
}

TEST_CASE("σ-norm (3.6) / σ (3.7) / d_σ (3.8)", "[motion]") {
  CHECK(sigma_norm(Vec2(3, 4)) == Approx(std::sqrt(26.0) - 1));
  CHECK(sigma_vec(Vec2(3, 4)).isApprox(Vec2(3, 4) / std::sqrt(26.0)));
  CHECK(sigma_scalar(-2) == Approx(-2 / std::sqrt(5.0)));
  Motion m{MotionConfig{}};
  CHECK(m.d_sigma() == Approx(std::sqrt(50.0) - 1));
}

TEST_CASE("φ (3.5) and the pair force (3.4) push apart and vanish beyond the cut-off", "[motion]") {
  MotionConfig c;
  Motion m(c);
  const double ds = std::sqrt(50.0) - 1;
  // z = 0.3: z / d_σ < h so ρ = 1; φ = σ(0.3 - d_σ) - 1.
  const double zs = 0.3 - ds;
  CHECK(m.phi(0.3) == Approx(zs / std::sqrt(1 + zs * zs) - 1));
  CHECK(m.phi(0.3) < -1.9);
  // Neighbour 3 m to the right pushes agent i to the left: φ < 0 times σ(+x).
  const Vec2 f = m.pair_force(Vec2(3, 0));
  CHECK(f.x() < 0);
  CHECK(f.y() == 0);
  const double z = std::sqrt(10.0) - 1;  // ||(3,0)||_σ
  CHECK(f.x() == Approx(m.phi(z) * 3 / std::sqrt(10.0)));
  // Sigma reading: zero from d = 7 m on (docs/readings.md 6).
  CHECK(m.cutoff() == Approx(7.0));
  CHECK(m.pair_force(Vec2(6.99, 0)).x() < 0);
  CHECK(m.pair_force(Vec2(7.01, 0)) == Vec2::Zero());
  // Literal reading ρ_h(z / d): zero from sqrt(64 - 1) ≈ 7.94 m on.
  c.bump_argument = BumpArgument::Literal;
  Motion lit(c);
  CHECK(lit.cutoff() == Approx(std::sqrt(63.0)));
  CHECK(lit.pair_force(Vec2(0, 7.9)).y() < 0);
  CHECK(lit.pair_force(Vec2(0, 7.95)) == Vec2::Zero());
  // (3.10) sums over the listed neighbours and scales by c^α.
  const Vec2 p[3] = {Vec2(0, 0), Vec2(3, 0), Vec2(0, -2)};
  const int nb[2] = {1, 2};
  CHECK(m.repulsion(p[0], p, nb, 2).isApprox(0.5 * (m.pair_force(Vec2(3, 0)) + m.pair_force(Vec2(0, -2)))));
}

TEST_CASE("PD tracking (3.11)", "[motion]") {
  Motion m{MotionConfig{}};
  // -0.5 (p - p_r) - 0.8 v = -0.5 (-3, -4) - 0.8 (0.5, -1) = (1.1, 2.8).
  CHECK(m.tracking(Vec2(1, 2), Vec2(0.5, -1), Vec2(4, 6)).isApprox(Vec2(1.1, 2.8)));
}

TEST_CASE("trapezoidal update (3.2) with the speed clamp", "[motion]") {
  MotionConfig c;
  Motion m(c);
  Vec2 p(0, 0), v(0.5, 0);
  m.integrate(p, v, Vec2(1, 0));  // v' = 0.5 + 1 * 0.5 = 1.0; p' = (0.5 + 1.0) / 2 * 0.5
  CHECK(v.isApprox(Vec2(1.0, 0)));
  CHECK(p.isApprox(Vec2(0.375, 0)));
  p = Vec2(0, 0);
  v = Vec2(1, 0);
  m.integrate(p, v, Vec2(0, 2));  // v' = (1, 1) clamped to (1, 1) / sqrt 2
  CHECK(v.isApprox(Vec2(1, 1) / std::sqrt(2.0)));
  CHECK(v.norm() == Approx(1.0));
  CHECK(p.isApprox(0.25 * (Vec2(1, 0) + Vec2(1, 1) / std::sqrt(2.0))));
  c.speed_limit = SpeedLimit::None;
  Motion free(c);
  p = Vec2(0, 0);
  v = Vec2(1, 0);
  free.integrate(p, v, Vec2(0, 2));
  CHECK(v.isApprox(Vec2(1, 1)));
  CHECK(p.isApprox(Vec2(0.5, 0.25)));
}

TEST_CASE("the repulsion keeps two agents flying head-on further apart than PD alone", "[motion]") {
  auto closest = [](double c_alpha) {
    MotionConfig c;
    c.c_alpha = c_alpha;
    Motion m(c);
    Vec2 p[2] = {Vec2(0, 0), Vec2(12, 0.2)}, v[2] = {Vec2::Zero(), Vec2::Zero()};
    const Vec2 target[2] = {Vec2(12, 0), Vec2(0, 0.2)};
    double best = 1e9;
    for (int t = 0; t < 200; ++t) {
      const Vec2 before = p[1] - p[0];
      Vec2 u[2];
      for (int i = 0; i < 2; ++i) {
        const int j = 1 - i;
        u[i] = c.c_alpha * m.pair_force(p[j] - p[i]) + m.tracking(p[i], v[i], target[i]);
      }
      for (int i = 0; i < 2; ++i) m.integrate(p[i], v[i], u[i]);
      // Closest approach along the straight segment between two ticks.
      const Vec2 after = p[1] - p[0], step = after - before;
      const double s = step.squaredNorm() > 0 ? std::clamp(-before.dot(step) / step.squaredNorm(), 0.0, 1.0) : 0.0;
      best = std::min(best, (before + s * step).norm());
    }
    return best;
  };
  const double without = closest(0.0), with = closest(0.5);
  CHECK(without == Approx(0.2).margin(0.01));
  CHECK(with > without + 0.05);  // weak head-on: the force mostly brakes (docs/model.md)
}
