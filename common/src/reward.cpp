#include "uavcov/reward.h"

#include <cmath>

#include "uavcov/actions.h"

namespace uavcov {

double step_reward(const RewardConfig& c, int action, int earlier_coverings) {
  if (earlier_coverings >= 1) return c.repeat * std::exp(c.c_r * (earlier_coverings - 1));
  return is_diagonal(action) ? c.diagonal : 0.0;
}

double episodic_reward(const RewardConfig& c, double T, double T_min) {
  const double hi = c.c1_T * T_min;
  const double lo = c.c2_T * T_min;
  if (T > hi) return 0.0;
  if (T > lo) return 0.5 * c.r_ref * (1.0 + std::cos(M_PI * (T - lo) / (hi - lo)));
  return c.r_ref;
}

}  // namespace uavcov
