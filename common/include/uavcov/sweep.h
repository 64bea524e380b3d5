// The classical baseline `--algo sweep` (not part of the thesis; docs/model.md, "The sweep
// baseline"): the γ cells are divided among the agents into balanced, connected regions, in
// the spirit of DARP's area division (Kapoutsis et al., 2017), and each agent covers its
// region along a boustrophedon (lawn-mower) path, one adjacent γ point per decision, flown by
// the same motion model and asked through the same decision interface as the learners.
//
// Every agent computes the same division from what the whole team knows: the start
// positions and who takes part (both in the coordinator's episode start), and who is still
// alive (the world names the living in every request). When a UAV is lost, the cells of its
// region are divided among the living regions next to them; the division depends only on
// the set of living agents, never on the order in which an agent heard of the losses.
#pragma once
#include <vector>

#include "uavcov/decision.h"
#include "uavcov/grid.h"

namespace uavcov {

// owner[cell index] = the agent whose region the cell belongs to.
struct Division {
  std::vector<int> owner;
  std::vector<int> seeds;  // per agent: its seed cell's index, -1 for an agent not taking part
};

// The division among the agents with alive[i] != 0, from their start positions:
//  1. seeds: each agent's start cell (the γ point closest to its start); an agent whose start
//     cell an agent of lower id already holds takes the free cell closest to its start cell;
//  2. growth: the smallest region (ties: the lower id) claims the free cell 4-adjacent to it
//     that is closest to its seed (squared cell distance; ties: the lower cell index), until
//     every cell is claimed, so each region is 4-connected;
//  3. balance: while the largest and the smallest region differ by two cells or more, a
//     chain of adjacent regions from a larger to a smaller one each hands the next a
//     boundary cell whose loss leaves it connected (the one closest to the receiver's seed),
//     so that every region stays connected and the ones between keep their size. It stops
//     when no chain is left (rare: a region that can only give cells it cannot lose).
// Throws std::invalid_argument if nobody is alive.
Division divide_area(const Grid& g, const std::vector<Vec2>& starts, const std::vector<char>& alive);

// `base` with the regions of the agents not alive now given to the living: the living
// regions grow over them as in step 2 (each one's cells stay its own).
Division redivide_area(const Grid& g, const Division& base, const std::vector<char>& alive);

// Cells per agent in a division (0 for an agent not taking part).
std::vector<int> region_sizes(const Division& d, int agents);
// Whether agent a's region is 4-connected (an empty region counts as connected).
bool region_connected(const Grid& g, const Division& d, int agent);

// A boustrophedon order of the cells `region` (indices): lanes of rows or of columns,
// alternating direction; of the eight orientations the one with the shortest flight from
// `from` through every cell (in moves of the nine actions, i.e. Chebyshev steps; ties: rows
// before columns, top before bottom, left before right).
std::vector<Cell> boustrophedon(const Grid& g, const std::vector<int>& region, Cell from);

// The planner as one agent's Policy (Brain asks it for every decision): towards the first
// cell of its path not yet covered in its own fused map, one adjacent γ point at a time and
// never onto a neighbour's next γ point (as (5.7)-(5.8)); with its path done, towards the
// nearest uncovered, unallocated γ point it knows of (as case 2, so that an area is covered
// whatever the maps miss); with its map full, it hovers.
class SweepPolicy : public Policy {
 public:
  SweepPolicy(const Grid& g, int agent) : grid_(&g), agent_(agent) {}
  bool plans() const override { return true; }
  void reset_team(const std::vector<Vec2>& starts, const std::vector<char>& alive) override;
  Decision plan(const DecisionContext& ctx, const DecisionRequest& req) override;
  int select(const DecisionContext& ctx) override;  // not asked: plans() is true

  // The division in use and this agent's path (tests, tools).
  const Division& division() const { return current_; }
  const std::vector<Cell>& path() const { return path_; }
  int redivisions() const { return redivisions_; }

 private:
  const Grid* grid_;
  int agent_;
  Division base_, current_;
  std::vector<char> alive_start_, alive_now_;
  std::vector<Cell> path_;
  std::size_t cursor_ = 0;
  bool started_ = false;
  int redivisions_ = 0;
};

}  // namespace uavcov
