// Initial conditions and evaluation over many of them (§6.1.2).
#pragma once
#include <cstdint>
#include <vector>

#include "uavcov/engine.h"

namespace uavcov {

// The start positions of initial condition `index` of a run with seed `seed`: the
// scenario's agents.initial_positions when given; otherwise N points drawn uniformly in the
// area from derive_seed(seed, stream::kInitialPositions, index), each redrawn until it is at
// least agents.min_start_separation from the points before it.
std::vector<Vec2> initial_positions(const Scenario& s, std::uint64_t seed, std::uint64_t index);

struct EvalResult {
  int inits = 0;
  double T_mean = 0;           // (6.2)
  double T_var = 0;            // (6.3), population variance (1/K)
  double covered_fraction = 0; // runs that covered the whole area
  double min_separation = 0;   // over all runs
  std::vector<EpisodeResult> runs;
};

// (6.2)-(6.3) over a list of T values.
void mean_and_variance(const std::vector<double>& T, double& mean, double& var);

// The statistics of a list of episodes (in-process or over DDS).
EvalResult summarize(std::vector<EpisodeResult> runs);
EvalResult evaluate(Engine& engine, std::uint64_t seed, int inits);

}  // namespace uavcov
