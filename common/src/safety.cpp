#include "uavcov/safety.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace uavcov {

namespace {
constexpr int kPasses = 30;          // cyclic projections per tick before the fallback
constexpr double kMargin = 1e-9;     // m kept beyond the target, against rounding
}  // namespace

SafetyFilter::SafetyFilter(double d, double v_max, double dt) : d_(d), v_max_(v_max), dt_(dt) {
  // Each agent moves at most v_max dt in a tick (|v|, |w| <= v_max): pairs farther apart than
  // d + 2 v_max dt (and a little) cannot come closer than d within it.
  const double r = d + 2.0 * v_max * dt + 1e-6;
  range2_ = r * r;
}

void SafetyFilter::clamp(Vec2& w) const { clamp_speed(w, v_max_); }

double SafetyFilter::gap(const Pair& c, const std::vector<Vec2>& p, const std::vector<Vec2>& v,
                         const std::vector<Vec2>& w) const {
  const Vec2 pi = p[c.i] + 0.5 * (v[c.i] + w[c.i]) * dt_;
  const Vec2 pj = p[c.j] + 0.5 * (v[c.j] + w[c.j]) * dt_;
  return c.n.dot(pi - pj) - c.target;
}

int SafetyFilter::apply(const std::vector<Vec2>& p, const std::vector<Vec2>& v, std::vector<Vec2>& w,
                        const std::vector<char>& alive) {
  const int n = static_cast<int>(p.size());
  pairs_.clear();
  for (int i = 0; i < n; ++i) {
    if (!alive[static_cast<std::size_t>(i)]) continue;
    for (int j = i + 1; j < n; ++j) {
      if (!alive[static_cast<std::size_t>(j)]) continue;
      const Vec2 z = p[i] - p[j];
      const double r2 = z.squaredNorm();
      if (r2 >= range2_) continue;
      const double r = std::sqrt(r2);
      // The separating direction: n . (p'_i - p'_j) <= |p'_i - p'_j|, so keeping the former
      // at the target keeps the distance at least there. Two agents on one point: by id.
      const Vec2 dir = r > 0 ? Vec2(z / r) : Vec2(1.0, 0.0);
      pairs_.push_back(Pair{i, j, dir, std::min(d_, r)});
    }
  }
  if (pairs_.empty()) return 0;
  w0_ = w;
  // Cyclic projections onto each pair's half-plane, the correction shared equally (each
  // agent does half, as in reciprocal velocity obstacles), then onto |w| <= v_max.
  bool settled = false;
  for (int pass = 0; pass < kPasses && !settled; ++pass) {
    settled = true;
    for (const Pair& c : pairs_) {
      const double g = gap(c, p, v, w) - kMargin;
      if (g >= 0) continue;
      settled = false;
      const double delta = -g / dt_;  // n . (w_i - w_j) grows by 2 delta: the gap by delta dt
      w[c.i] += delta * c.n;
      w[c.j] -= delta * c.n;
      clamp(w[c.i]);
      clamp(w[c.j]);
    }
  }
  bool ok = true;
  for (const Pair& c : pairs_) ok = ok && gap(c, p, v, w) >= 0;
  if (!ok) {
    // Exact fallback, per group of agents linked by close pairs: w = -v (every agent of the
    // group stays where it is, which keeps every pair where it is now) blended towards the
    // projected w by the largest λ in [0, 1] that keeps every pair of the group at its
    // target; each constraint is linear in λ. |w| <= v_max holds by convexity.
    ++fallbacks_;
    comp_.resize(static_cast<std::size_t>(n));
    std::iota(comp_.begin(), comp_.end(), 0);
    auto root = [&](int x) {
      while (comp_[static_cast<std::size_t>(x)] != x) x = comp_[static_cast<std::size_t>(x)] = comp_[static_cast<std::size_t>(comp_[static_cast<std::size_t>(x)])];
      return x;
    };
    for (const Pair& c : pairs_) {
      const int a = root(c.i), b = root(c.j);
      if (a != b) comp_[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    }
    std::vector<double> lambda(static_cast<std::size_t>(n), 1.0);
    for (const Pair& c : pairs_) {
      const Vec2 di = 0.5 * (v[c.i] + w[c.i]) * dt_, dj = 0.5 * (v[c.j] + w[c.j]) * dt_;
      const double now = c.n.dot(p[c.i] - p[c.j]);  // >= target
      const double rate = c.n.dot(di - dj);
      if (now + rate >= c.target) continue;
      const double l = rate < 0 ? std::max(0.0, (now - c.target) / -rate * (1.0 - 1e-9)) : 0.0;
      double& lc = lambda[static_cast<std::size_t>(root(c.i))];
      lc = std::min(lc, l);
    }
    for (int i = 0; i < n; ++i) {
      const double l = lambda[static_cast<std::size_t>(root(i))];
      if (l < 1.0 && alive[static_cast<std::size_t>(i)]) w[i] = -v[i] + l * (w[i] + v[i]);
    }
  }
  int changed = 0;
  for (int i = 0; i < n; ++i) changed += w[i] != w0_[i];
  return changed;
}

}  // namespace uavcov
