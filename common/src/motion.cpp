#include "uavcov/motion.h"

#include <cmath>

namespace uavcov {

double sigma_norm(const Vec2& z) { return std::sqrt(1.0 + z.squaredNorm()) - 1.0; }
Vec2 sigma_vec(const Vec2& z) { return z / std::sqrt(1.0 + z.squaredNorm()); }
double sigma_scalar(double z) { return z / std::sqrt(1.0 + z * z); }

double bump(double x, double h) {
  if (x >= 0.0 && x < h) return 1.0;
  if (x >= h && x < 1.0) return 0.5 * (1.0 + std::cos(M_PI * (x - h) / (1.0 - h)));
  return 0.0;
}

Motion::Motion(const MotionConfig& c) : c_(c) {
  d_sigma_ = std::sqrt(1.0 + c.d * c.d) - 1.0;
  bump_scale_ = c.bump_argument == BumpArgument::Sigma ? d_sigma_ : c.d;
  // φ vanishes once ||z||_σ >= bump_scale, i.e. ||z|| >= sqrt((bump_scale + 1)^2 - 1).
  cutoff_ = std::sqrt((bump_scale_ + 1.0) * (bump_scale_ + 1.0) - 1.0);
  cutoff2_ = cutoff_ * cutoff_;
}

double Motion::phi(double z) const { return bump(z / bump_scale_, c_.h) * (sigma_scalar(z - d_sigma_) - 1.0); }

Vec2 Motion::pair_force(const Vec2& z) const {
  const double r2 = z.squaredNorm();
  if (r2 >= cutoff2_) return Vec2::Zero();
  const double root = std::sqrt(1.0 + r2);  // shared by (3.6) and (3.7)
  return phi(root - 1.0) * (z / root);
}

Vec2 Motion::repulsion(const Vec2& p_i, const Vec2* p, const int* neighbours, int count) const {
  Vec2 f = Vec2::Zero();
  for (int n = 0; n < count; ++n) f += pair_force(p[neighbours[n]] - p_i);
  return c_.c_alpha * f;
}

Vec2 Motion::tracking(const Vec2& p, const Vec2& v, const Vec2& target) const {
  return -c_.c1_gamma * (p - target) - c_.c2_gamma * v;
}

Vec2 Motion::next_velocity(const Vec2& v, const Vec2& u) const {
  Vec2 v_next = v + u * c_.dt;
  if (c_.speed_limit == SpeedLimit::Clamp) clamp_speed(v_next, c_.v_max);
  return v_next;
}

void Motion::advance(Vec2& p, Vec2& v, const Vec2& v_next) const {
  p += 0.5 * (v + v_next) * c_.dt;
  v = v_next;
}

void Motion::integrate(Vec2& p, Vec2& v, const Vec2& u) const { advance(p, v, next_velocity(v, u)); }

}  // namespace uavcov
