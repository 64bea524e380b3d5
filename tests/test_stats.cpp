// Paired statistics of `uavcov compare` (stats.h) against published values.
#include <catch2/catch.hpp>

#include <cmath>

#include "uavcov/stats.h"

using namespace uavcov;

TEST_CASE("the Wilcoxon signed-rank test gives the published exact p-values", "[stats]") {
  bool exact = false;
  // R's ?wilcox.test example (Hollander & Wolfe, depression scale): V = 40, one-sided p = 0.01953.
  const std::vector<double> x{1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30};
  const std::vector<double> y{0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29};
  std::vector<double> d;
  for (std::size_t i = 0; i < x.size(); ++i) d.push_back(x[i] - y[i]);
  CHECK(wilcoxon_signed_rank(d, exact) == Approx(2 * 0.01953125).epsilon(1e-9));
  CHECK(exact);
  // SciPy's ?wilcoxon example (Fisher's height differences): exact p = 0.041259765625.
  CHECK(wilcoxon_signed_rank({6, 8, 14, 16, 23, 24, 28, 29, 41, -48, 49, 56, 60, -67, 75}, exact) ==
        Approx(0.041259765625).epsilon(1e-12));
  CHECK(exact);
  // Zeros are dropped; nothing left: p = 1. All five positive: p = 2 / 2^5.
  CHECK(wilcoxon_signed_rank({0, 0}, exact) == 1.0);
  CHECK(wilcoxon_signed_rank({1, 2, 3, 4, 5, 0}, exact) == Approx(0.0625));
}

TEST_CASE("the Wilcoxon normal approximation handles ties and large samples", "[stats]") {
  bool exact = true;
  // Ties (times are whole half-seconds): the normal approximation, with the tie correction.
  std::vector<double> sym;
  for (int i = 0; i < 40; ++i) sym.push_back(i % 2 ? 0.5 : -0.5);
  CHECK(wilcoxon_signed_rank(sym, exact) == 1.0);
  CHECK_FALSE(exact);
  std::vector<double> pos(40, 1.5);
  pos[3] = 2.0;
  const double p = wilcoxon_signed_rank(pos, exact);
  CHECK_FALSE(exact);
  // n = 40, all positive: W+ = 820, mean 410, var = 40*41*81/24 - tie term; far in the tail.
  CHECK(p < 1e-6);
  CHECK(p > 0);
}

TEST_CASE("paired statistics: mean difference, its bootstrap interval, wins, ties and losses", "[stats]") {
  const std::vector<double> a{140, 141, 150, 139.5, 142};
  const std::vector<double> b{145, 141, 149, 150.0, 150};
  const PairedStats s = paired_stats(a, b);
  CHECK(s.n == 5);
  CHECK(s.mean_a == Approx(142.5));
  CHECK(s.mean_b == Approx(147.0));
  CHECK(s.mean_diff == Approx(-4.5));
  CHECK(s.wins == 3);
  CHECK(s.ties == 1);
  CHECK(s.losses == 1);
  CHECK(s.ci_low <= s.mean_diff);
  CHECK(s.ci_high >= s.mean_diff);
  CHECK(s.ci_low >= -10.5);  // no resample's mean lies outside the smallest and largest difference
  CHECK(s.ci_high <= 1.0);
  const PairedStats again = paired_stats(a, b);
  CHECK(again.ci_low == s.ci_low);
  CHECK(again.ci_high == s.ci_high);
  // Every difference the same: the interval is that difference.
  const PairedStats c = paired_stats({2, 3, 4}, {1, 2, 3});
  CHECK(c.ci_low == 1.0);
  CHECK(c.ci_high == 1.0);
  CHECK_THROWS_AS(paired_stats({1}, {1, 2}), std::invalid_argument);
  CHECK_THROWS_AS(paired_stats({}, {}), std::invalid_argument);
  CHECK_THROWS_AS(paired_stats({NAN}, {1}), std::invalid_argument);
  CHECK(normal_half_width({1, 2, 3, 4}) == Approx(1.96 * std::sqrt(5.0 / 3.0) / 2));
}
