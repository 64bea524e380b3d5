#pragma once
#include <Eigen/Core>
#include <cmath>

namespace uavcov {
// Positions and velocities in metres and metres per second, x to the right, y up, the
// area's bottom-left corner at (0, 0).
using Vec2 = Eigen::Vector2d;

// Scales v down to speed v_max where it is faster (docs/readings.md 5); else leaves it as it is.
inline void clamp_speed(Vec2& v, double v_max) {
  const double s2 = v.squaredNorm();
  if (s2 > v_max * v_max) v *= v_max / std::sqrt(s2);
}
}  // namespace uavcov
