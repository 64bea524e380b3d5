// The MAS motion model of §3.2: double integrators (3.1) updated by the trapezoid (3.2),
// driven by u = u^α + u^γ (3.12): repulsion from neighbours (3.4)-(3.10) and PD tracking of
// the target γ point (3.11).
#pragma once
#include <vector>

#include "uavcov/geometry.h"
#include "uavcov/scenario.h"

namespace uavcov {

// (3.6) σ-norm ||z||_σ = sqrt(1 + ||z||^2) - 1.
double sigma_norm(const Vec2& z);
// (3.7) σ(z) = z / sqrt(1 + ||z||^2), for vectors and scalars.
Vec2 sigma_vec(const Vec2& z);
double sigma_scalar(double z);
// (3.9) the bump function ρ_h.
double bump(double x, double h);

class Motion {
 public:
  explicit Motion(const MotionConfig& c);

  // (3.8) d_σ = sqrt(1 + d^2) - 1.
  double d_sigma() const { return d_sigma_; }
  // (3.5) φ(z) = ρ_h(z / d_bump) (σ(z - d_σ) - 1), with d_bump = d_σ (docs/readings.md 6) or d.
  double phi(double z) const;
  // The distance beyond which φ is zero: d (sigma reading) or ≈ 7.94 m (literal, d = 7).
  double cutoff() const { return cutoff_; }
  // (3.4)/(3.10) c^α Σ_j φ(||p_j - p_i||_σ) σ(p_j - p_i) over the given neighbours.
  Vec2 repulsion(const Vec2& p_i, const Vec2* p, const int* neighbours, int count) const;
  // The force of one neighbour at offset z = p_j - p_i, without c^α.
  Vec2 pair_force(const Vec2& z) const;
  // (3.11) u^γ = -c1^γ (p_i - p_r) - c2^γ v_i.
  Vec2 tracking(const Vec2& p, const Vec2& v, const Vec2& target) const;
  // (3.2) v' = v + u dt, then |v'| <= v_max (docs/readings.md 5), p' = p + (v + v') dt / 2.
  void integrate(Vec2& p, Vec2& v, const Vec2& u) const;
  // The two halves of integrate(): v' (clamped), then p and v advanced with it (the safety
  // layer changes v' in between).
  Vec2 next_velocity(const Vec2& v, const Vec2& u) const;
  void advance(Vec2& p, Vec2& v, const Vec2& v_next) const;

  const MotionConfig& config() const { return c_; }

 private:
  MotionConfig c_;
  double d_sigma_;
  double bump_scale_;  // d_σ or d
  double cutoff_;
  double cutoff2_;
};

}  // namespace uavcov
