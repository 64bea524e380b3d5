#include "uavcov/stats.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "uavcov/rng.h"

namespace uavcov {

double wilcoxon_signed_rank(const std::vector<double>& d_in, bool& exact) {
  std::vector<double> d;
  for (double x : d_in)
    if (x != 0) d.push_back(x);
  exact = true;
  const int n = static_cast<int>(d.size());
  if (n == 0) return 1.0;
  // Average ranks of |d|, ties sharing theirs.
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int i, int j) { return std::fabs(d[static_cast<std::size_t>(i)]) < std::fabs(d[static_cast<std::size_t>(j)]); });
  std::vector<double> rank(static_cast<std::size_t>(n));
  double tie_term = 0;  // sum of t^3 - t over groups of ties
  bool ties = false;
  for (int k = 0; k < n;) {
    int e = k;
    while (e + 1 < n && std::fabs(d[static_cast<std::size_t>(order[static_cast<std::size_t>(e + 1)])]) ==
                            std::fabs(d[static_cast<std::size_t>(order[static_cast<std::size_t>(k)])]))
      ++e;
    const double r = (k + e + 2) / 2.0;  // ranks k+1 .. e+1
    for (int m = k; m <= e; ++m) rank[static_cast<std::size_t>(order[static_cast<std::size_t>(m)])] = r;
    const double t = e - k + 1;
    if (t > 1) {
      ties = true;
      tie_term += t * t * t - t;
    }
    k = e + 1;
  }
  double w_plus = 0;
  for (int i = 0; i < n; ++i)
    if (d[static_cast<std::size_t>(i)] > 0) w_plus += rank[static_cast<std::size_t>(i)];
  if (n <= 25 && !ties) {
    // The exact distribution of W+ under the null: each rank's sign a fair coin.
    const int max = n * (n + 1) / 2;
    std::vector<double> count(static_cast<std::size_t>(max + 1), 0.0);
    count[0] = 1;
    for (int r = 1; r <= n; ++r)
      for (int s = max; s >= r; --s) count[static_cast<std::size_t>(s)] += count[static_cast<std::size_t>(s - r)];
    const double total = std::ldexp(1.0, n);
    const int w = static_cast<int>(std::lround(w_plus));
    double le = 0, ge = 0;
    for (int s = 0; s <= max; ++s) {
      if (s <= w) le += count[static_cast<std::size_t>(s)];
      if (s >= w) ge += count[static_cast<std::size_t>(s)];
    }
    return std::min(1.0, 2 * std::min(le, ge) / total);
  }
  exact = false;
  const double mean = n * (n + 1) / 4.0;
  const double var = n * (n + 1) * (2.0 * n + 1) / 24.0 - tie_term / 48.0;
  if (var <= 0) return 1.0;
  const double diff = w_plus - mean;
  const double z = (std::fabs(diff) - 0.5) / std::sqrt(var);  // continuity correction
  if (z <= 0) return 1.0;
  return std::min(1.0, std::erfc(z / std::sqrt(2.0)));
}

double normal_half_width(const std::vector<double>& x) {
  const std::size_t n = x.size();
  if (n < 2) return 0;
  const double m = std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(n);
  double ss = 0;
  for (double v : x) ss += (v - m) * (v - m);
  return 1.96 * std::sqrt(ss / static_cast<double>(n - 1)) / std::sqrt(static_cast<double>(n));
}

PairedStats paired_stats(const std::vector<double>& a, const std::vector<double>& b, int resamples) {
  if (a.size() != b.size()) throw std::invalid_argument("paired_stats: " + std::to_string(a.size()) + " values against " + std::to_string(b.size()));
  if (a.empty()) throw std::invalid_argument("paired_stats: no pairs");
  if (resamples < 1) throw std::invalid_argument("paired_stats: resamples must be at least 1");
  PairedStats s;
  s.n = static_cast<int>(a.size());
  std::vector<double> d(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(a[i]) || !std::isfinite(b[i]))
      throw std::invalid_argument("paired_stats: pair " + std::to_string(i) + " holds a value that is not finite");
    d[i] = a[i] - b[i];
    s.mean_a += a[i];
    s.mean_b += b[i];
    s.mean_diff += d[i];
    if (a[i] < b[i]) ++s.wins;
    else if (a[i] == b[i]) ++s.ties;
    else ++s.losses;
  }
  const double n = static_cast<double>(s.n);
  s.mean_a /= n;
  s.mean_b /= n;
  s.mean_diff /= n;
  Rng rng(derive_seed(0xb007'57a7'0000'0001ULL, a.size(), static_cast<std::uint64_t>(resamples)));
  std::vector<double> means(static_cast<std::size_t>(resamples));
  for (double& m : means) {
    double sum = 0;
    for (std::size_t i = 0; i < d.size(); ++i) sum += d[rng.below(static_cast<std::uint32_t>(d.size()))];
    m = sum / n;
  }
  std::sort(means.begin(), means.end());
  const auto at = [&](double q) {
    const auto k = static_cast<std::size_t>(std::clamp(std::floor(q * (resamples - 1) + 0.5), 0.0, resamples - 1.0));
    return means[k];
  };
  s.ci_low = at(0.025);
  s.ci_high = at(0.975);
  s.p_wilcoxon = wilcoxon_signed_rank(d, s.exact);
  return s;
}

}  // namespace uavcov
