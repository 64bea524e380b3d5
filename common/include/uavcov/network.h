// The communication graph of a tick (docs/faults.md, "The network's story"): the r_c graph
// of the agents alive at the tick (3.3), its connected components, its algebraic
// connectivity (the second-smallest eigenvalue of its Laplacian: 0 when disconnected, larger
// the better connected) and the fraction of pairs within r_c. Pure: computed from positions,
// for observers and reports; never part of a result's hash.
#pragma once
#include <vector>

#include "uavcov/grid.h"

namespace uavcov {

struct GraphMetrics {
  int agents = 0;                       // alive at the tick
  int links = 0;                        // pairs within r_c
  int components = 0;                   // connected components (0 with no agent)
  double algebraic_connectivity = 0;    // λ2 of the Laplacian (0 for fewer than two agents)
  double pairs_in_range = 1;            // links / (agents (agents - 1) / 2); 1 for fewer than two
};

// `alive` empty: every agent.
GraphMetrics graph_metrics(const std::vector<Vec2>& positions, const std::vector<char>& alive, double rc);

// The mean of the per-tick metrics of an episode and their worst values.
struct GraphSummary {
  int ticks = 0;
  double mean_components = 0, max_components = 0;
  double mean_connectivity = 0, min_connectivity = 0;
  double mean_pairs_in_range = 0, min_pairs_in_range = 0;
  void add(const GraphMetrics& m);
};

}  // namespace uavcov
