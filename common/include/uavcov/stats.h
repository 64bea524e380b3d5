// Paired comparisons of two methods over the same initial conditions (`uavcov compare`,
// docs/results.md): the differences' mean with a 95 % bootstrap interval, the Wilcoxon
// signed-rank test and wins, ties and losses. Pure and deterministic: the bootstrap draws
// from a fixed stream, so the same differences always give the same interval.
#pragma once
#include <vector>

namespace uavcov {

struct PairedStats {
  int n = 0;                // pairs
  double mean_a = 0, mean_b = 0;
  double mean_diff = 0;     // mean of a - b
  double ci_low = 0, ci_high = 0;  // 95 % percentile bootstrap interval of the mean difference
  double p_wilcoxon = 1;    // two-sided; exact for n <= 25 nonzero differences without ties,
                            // else the normal approximation with tie and continuity corrections
  bool exact = false;       // which of the two the p-value is
  int wins = 0, ties = 0, losses = 0;  // a < b (a shorter time wins), a == b, a > b
};

// a[i] and b[i] are the same initial condition's values of the two methods (sizes equal).
// `resamples` bootstrap means (at least 1). Throws std::invalid_argument on empty or unequal
// inputs or a value that is not finite.
PairedStats paired_stats(const std::vector<double>& a, const std::vector<double>& b, int resamples = 10000);

// The Wilcoxon signed-rank test of differences d (zeros dropped, as Wilcoxon did): the
// two-sided p-value; `exact` says which way it was computed.
double wilcoxon_signed_rank(const std::vector<double>& d, bool& exact);

// The 95 % interval of a mean by the normal approximation, mean ± 1.96 s / sqrt(n) with the
// sample standard deviation (n - 1): the half-width (0 for n < 2).
double normal_half_width(const std::vector<double>& x);

}  // namespace uavcov
