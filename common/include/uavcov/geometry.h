#pragma once
#include <Eigen/Core>

namespace uavcov {
// Positions and velocities in metres and metres per second, x to the right, y up, the
// area's bottom-left corner at (0, 0).
using Vec2 = Eigen::Vector2d;
}  // namespace uavcov
