#include "uavcov/eval.h"

#include <algorithm>
#include <limits>

#include "uavcov/rng.h"

namespace uavcov {

std::vector<Vec2> initial_positions(const Scenario& s, std::uint64_t seed, std::uint64_t index) {
  if (!s.agents.initial_positions.empty()) return s.agents.initial_positions;
  Rng rng(derive_seed(seed, stream::kInitialPositions, index));
  std::vector<Vec2> out;
  const double sep2 = s.agents.min_start_separation * s.agents.min_start_separation;
  while (static_cast<int>(out.size()) < s.agents.count) {
    const double x = rng.uniform(0.0, s.area.width);
    const double y = rng.uniform(0.0, s.area.height);
    const Vec2 p(x, y);
    bool ok = true;
    for (const Vec2& q : out) ok = ok && (p - q).squaredNorm() >= sep2;
    if (ok) out.push_back(p);
  }
  return out;
}

void mean_and_variance(const std::vector<double>& T, double& mean, double& var) {
  mean = var = 0;
  if (T.empty()) return;
  for (double t : T) mean += t;
  mean /= static_cast<double>(T.size());
  for (double t : T) var += (t - mean) * (t - mean);
  var /= static_cast<double>(T.size());
}

EvalResult summarize(std::vector<EpisodeResult> runs) {
  EvalResult e;
  e.inits = static_cast<int>(runs.size());
  std::vector<double> T;
  int covered = 0;
  e.min_separation = std::numeric_limits<double>::infinity();
  for (const EpisodeResult& r : runs) {
    T.push_back(r.T);
    covered += r.covered;
    e.min_separation = std::min(e.min_separation, r.min_separation);
  }
  mean_and_variance(T, e.T_mean, e.T_var);
  e.covered_fraction = runs.empty() ? 0.0 : static_cast<double>(covered) / static_cast<double>(runs.size());
  e.runs = std::move(runs);
  return e;
}

EvalResult evaluate(Engine& engine, std::uint64_t seed, int inits) {
  std::vector<EpisodeResult> runs;
  for (int k = 0; k < inits; ++k) {
    EpisodeOptions opt;
    opt.episode = k;  // as a fleet numbers the episodes of `launch --episodes K`
    runs.push_back(engine.run(initial_positions(engine.scenario(), seed, static_cast<std::uint64_t>(k)), opt));
  }
  return summarize(std::move(runs));
}

}  // namespace uavcov
