// Rewards of §4.4.
#pragma once
#include "uavcov/scenario.h"

namespace uavcov {

// (4.6), first three cases. `earlier_coverings` is how often the target γ point γ' had been
// covered, by any agent, before this action (docs/readings.md 20): 0 gives 0 for a horizontal or
// vertical move and reward.diagonal (-0.3) for a diagonal one; k_r >= 1 gives the repeat
// penalty reward.repeat * e^{c_r (k_r - 1)} (-0.2 e^{c_r (k_r - 1)}).
double step_reward(const RewardConfig& c, int action, int earlier_coverings);

// (4.7) with the last case read as T <= c2_T T_min (docs/readings.md 17):
//   0                                                  if T > c1_T T_min
//   r_ref/2 [1 + cos(π (T - c2_T T_min) / ((c1_T - c2_T) T_min))]   if c2_T T_min < T <= c1_T T_min
//   r_ref                                              if T <= c2_T T_min
double episodic_reward(const RewardConfig& c, double T, double T_min);

// The coordinator's R(T) for the whole team: (4.7) when the area was covered, 0 after a
// time-out.
inline double team_reward(const RewardConfig& c, bool covered, double T, double T_min) {
  return covered ? episodic_reward(c, T, T_min) : 0.0;
}

}  // namespace uavcov
