#include "uavcov/network.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <numeric>

namespace uavcov {

GraphMetrics graph_metrics(const std::vector<Vec2>& positions, const std::vector<char>& alive, double rc) {
  std::vector<int> ids;
  for (std::size_t i = 0; i < positions.size(); ++i)
    if (alive.empty() || alive[i]) ids.push_back(static_cast<int>(i));
  GraphMetrics m;
  const int n = static_cast<int>(ids.size());
  m.agents = n;
  if (n == 0) return m;
  std::vector<int> root(static_cast<std::size_t>(n));
  std::iota(root.begin(), root.end(), 0);
  auto find = [&](int a) {
    while (root[static_cast<std::size_t>(a)] != a) a = root[static_cast<std::size_t>(a)] = root[static_cast<std::size_t>(root[static_cast<std::size_t>(a)])];
    return a;
  };
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(n, n);
  const double rc2 = rc * rc;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      const Vec2 d = positions[static_cast<std::size_t>(ids[static_cast<std::size_t>(a)])] -
                     positions[static_cast<std::size_t>(ids[static_cast<std::size_t>(b)])];
      if (d.squaredNorm() > rc2) continue;
      ++m.links;
      L(a, b) = L(b, a) = -1;
      L(a, a) += 1;
      L(b, b) += 1;
      root[static_cast<std::size_t>(find(a))] = find(b);
    }
  for (int a = 0; a < n; ++a) m.components += find(a) == a ? 1 : 0;
  if (n >= 2) {
    m.pairs_in_range = m.links / (0.5 * n * (n - 1));
    if (m.components > 1) {
      m.algebraic_connectivity = 0;
    } else {
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(L, Eigen::EigenvaluesOnly);
      m.algebraic_connectivity = std::max(0.0, es.eigenvalues()(1));
    }
  }
  return m;
}

void GraphSummary::add(const GraphMetrics& m) {
  const double c = m.components, l = m.algebraic_connectivity, p = m.pairs_in_range;
  if (ticks == 0) {
    max_components = c;
    min_connectivity = l;
    min_pairs_in_range = p;
  } else {
    max_components = std::max(max_components, c);
    min_connectivity = std::min(min_connectivity, l);
    min_pairs_in_range = std::min(min_pairs_in_range, p);
  }
  ++ticks;
  mean_components += (c - mean_components) / ticks;
  mean_connectivity += (l - mean_connectivity) / ticks;
  mean_pairs_in_range += (p - mean_pairs_in_range) / ticks;
}

}  // namespace uavcov
