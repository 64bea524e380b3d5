// The optional safety layer (safety.enabled; not part of the thesis, docs/model.md): a
// filter on the next velocities that keeps every pair of living agents at least
// safety.min_separation apart at every tick, changing the velocities the motion model
// commands (PD tracking + repulsion, then |v| <= v_max) as little as it can.
#pragma once
#include <vector>

#include "uavcov/geometry.h"

namespace uavcov {

class SafetyFilter {
 public:
  // `d`: the separation kept (m); `v_max`, `dt`: the motion model's (motion.speed_limit
  // must be clamp, so that every velocity has |v| <= v_max).
  SafetyFilter(double d, double v_max, double dt);

  // p, v: positions and velocities at this tick; w: the commanded next velocities, changed
  // in place so that after p' = p + (v + w) dt / 2 every pair of living agents that is at
  // least d apart now is at least d apart then, and a pair closer than d now does not come
  // closer. |w| <= v_max stays. Deterministic: pairs in id order. Returns the number of
  // agents whose w changed.
  int apply(const std::vector<Vec2>& p, const std::vector<Vec2>& v, std::vector<Vec2>& w, const std::vector<char>& alive);

  // Ticks where the projections did not settle and the exact fallback was used (tests).
  long fallbacks() const { return fallbacks_; }

 private:
  struct Pair {
    int i, j;
    Vec2 n;         // unit vector from p_j to p_i now
    double target;  // min(d, |p_i - p_j|): what n . (p'_i - p'_j) must reach
  };
  double gap(const Pair& c, const std::vector<Vec2>& p, const std::vector<Vec2>& v, const std::vector<Vec2>& w) const;
  void clamp(Vec2& w) const;

  double d_, v_max_, dt_, range2_;
  long fallbacks_ = 0;
  std::vector<Pair> pairs_;
  std::vector<Vec2> w0_;
  std::vector<int> comp_;
};

}  // namespace uavcov
