#include <catch2/catch.hpp>

#include "helpers.h"
#include <initializer_list>
#include <vector>

#include "uavcov/decision.h"
#include "uavcov/rng.h"
#include <cmath>

using namespace uavcov;
using uavcov::test::set_of;

namespace {
const Grid g(50, 50, 4.5);  // 8 x 8
}  // namespace

TEST_CASE("A'_i (5.3) drops covered points and the neighbours' next points", "[decision]") {
  CellSet map(g.cells());
  const Cell c{3, 3};
  CHECK(restricted_actions(g, c, map, nullptr, 0) == ActionSet::all());
  map.set(g.index(c));                     // action 1: the point itself, covered
  map.set(g.index(apply_action(c, 2)));    // right, covered
  CellSet other(g.cells());
  // A neighbour whose *current* point is up-left (5) but whose *next* point is down (8):
  // only its next point is excluded (docs/readings.md 13).
  const NeighbourView nb{1, apply_action(c, 5), apply_action(c, 8), &other};
  CHECK(restricted_actions(g, c, map, &nb, 1) == set_of({3, 4, 5, 6, 7, 9}));
  // At a corner the boundary reduction applies first.
  CHECK(restricted_actions(g, Cell{0, 0}, CellSet(g.cells()), nullptr, 0) == set_of({1, 2, 8, 9}));
}

TEST_CASE("untrained case-1 selection and its tie-break", "[decision]") {
  DecisionContext ctx;
  ctx.restricted = set_of({3, 8, 9});
  // MC-Q: all-zero Q-row, argmax ties: lowest action number.
  CHECK(UntrainedMcqPolicy(TieBreak::LowestAction).select(ctx) == 3);
  CHECK(UntrainedMcqPolicy(TieBreak::HighestAction).select(ctx) == 9);
  // MI-Q: horizontal/vertical first (Algorithm 6), then the tie-break.
  CHECK(UntrainedMiqPolicy(TieBreak::LowestAction).select(ctx) == 8);
  ctx.restricted = set_of({2, 3, 6});
  CHECK(UntrainedMiqPolicy(TieBreak::LowestAction).select(ctx) == 2);
  CHECK(UntrainedMiqPolicy(TieBreak::HighestAction).select(ctx) == 6);
  ctx.restricted = set_of({5, 9});  // only diagonals left
  CHECK(UntrainedMiqPolicy(TieBreak::LowestAction).select(ctx) == 5);
  CHECK(pick_tied(ActionSet(), TieBreak::LowestAction) == 0);
}

TEST_CASE("case 2: nearest unvisited unallocated point (5.6) / adjacent step towards it (5.7)-(5.8)", "[decision]") {
  CellSet map(g.cells());
  for (int i = 0; i < g.cells(); ++i) map.set(i);
  // Uncovered: (3, 7) and (6, 0). From near (3, 2) the nearest is (6, 0)? No: measure.
  const Cell far_right{3, 7}, bottom_left{6, 0};
  map.words()[0] &= ~(std::uint64_t{1} << g.index(far_right));
  map.words()[0] &= ~(std::uint64_t{1} << g.index(bottom_left));
  const Vec2 pos = g.centre(Cell{3, 2});
  // |(3,2)->(3,7)| = 5 cells = 31.25 m; |(3,2)->(6,0)| = sqrt(9 + 4) cells = 22.5 m.
  CHECK(nearest_unallocated(g, map, nullptr, 0, pos) == bottom_left);
  // Allocated to a neighbour: skipped.
  CellSet other(g.cells());
  const NeighbourView nb{1, Cell{5, 0}, bottom_left, &other};
  CHECK(nearest_unallocated(g, map, &nb, 1, pos) == far_right);
  // The step from (3, 2) towards (6, 0) is down-left (7).
  CHECK(step_towards(g, Cell{3, 2}, bottom_left, nullptr, 0) == 7);
  // With (4, 1) allocated to a neighbour, the next closest adjacent point: down (8) to (4, 2)
  // is sqrt(4+4) = 2.83 cells away, left (6) to (3, 1) is sqrt(9+1) = 3.16: down.
  const NeighbourView blocker{2, Cell{4, 1}, Cell{4, 1}, &other};
  CHECK(step_towards(g, Cell{3, 2}, bottom_left, &blocker, 1) == 8);
  // S^γ empty: no goal.
  CellSet full(g.cells());
  for (int i = 0; i < g.cells(); ++i) full.set(i);
  CHECK_FALSE(nearest_unallocated(g, full, nullptr, 0, pos).valid());
}

TEST_CASE("Brain: reach marks the map / fuses neighbours / goes through the three cases", "[decision]") {
  Brain b(g, 0, make_untrained_policy(Algorithm::Miq, TieBreak::LowestAction, g, 0));
  b.reset(Cell{0, 0});
  CHECK(b.current() == Cell{0, 0});
  CHECK(b.next() == Cell{0, 0});  // initial action 1
  CHECK(b.map().count() == 0);

  CellSet theirs(g.cells());
  theirs.set(g.index(Cell{0, 1}));
  theirs.set(g.index(Cell{5, 5}));
  const NeighbourView nb{1, Cell{5, 5}, Cell{1, 0}, &theirs};
  DecisionRequest req;
  req.reason = DecisionReason::Reached;
  req.position = g.centre(Cell{0, 0});
  req.neighbours = &nb;
  req.neighbour_count = 1;
  Decision d = b.decide(req);
  // Own point marked, neighbour's map fused.
  CHECK(b.map().test(g.index(Cell{0, 0})));
  CHECK(b.map().test(g.index(Cell{0, 1})));
  CHECK(b.map().test(g.index(Cell{5, 5})));
  // A' at the corner: {1,2,8,9} minus covered (1: own, 2: (0,1)) minus neighbour's next (8: (1,0)).
  CHECK(d.kase == DecisionCase::Restricted);
  CHECK(d.restricted == set_of({9}));
  CHECK(d.action == 9);
  CHECK(d.target == Cell{1, 1});
  CHECK(b.next() == Cell{1, 1});
  CHECK(b.current() == Cell{0, 0});

  // Conflict re-plan: from the current state, the contested point now someone's next.
  const NeighbourView winner{1, Cell{2, 2}, Cell{1, 1}, &theirs};
  req.reason = DecisionReason::Conflict;
  req.neighbours = &winner;
  d = b.decide(req);
  CHECK(b.current() == Cell{0, 0});  // a conflict does not mark or move the current point
  CHECK(d.kase == DecisionCase::Restricted);
  CHECK(d.target == Cell{1, 0});  // 8: (1, 0) is free again, 9 is taken

  // Case 3: everything covered.
  CellSet all(g.cells());
  for (int i = 0; i < g.cells(); ++i) all.set(i);
  const NeighbourView done{1, Cell{2, 2}, Cell{2, 2}, &all};
  req.reason = DecisionReason::Reached;
  req.neighbours = &done;
  d = b.decide(req);
  CHECK(d.kase == DecisionCase::Hover);
  CHECK(d.action == 1);
  CHECK(d.target == Cell{1, 0});
  CHECK(b.hovering());
}

TEST_CASE("Brain case 2 steps through covered points towards the nearest free one", "[decision]") {
  Brain b(g, 0, make_untrained_policy(Algorithm::Mcq, TieBreak::LowestAction, g, 0));
  b.reset(Cell{3, 3});
  CellSet theirs(g.cells());
  for (int i = 0; i < g.cells(); ++i) theirs.set(i);
  theirs.words()[0] &= ~(std::uint64_t{1} << g.index(Cell{3, 6}));
  const NeighbourView nb{1, Cell{7, 7}, Cell{7, 7}, &theirs};
  DecisionRequest req;
  req.position = g.centre(Cell{3, 3});
  req.neighbours = &nb;
  req.neighbour_count = 1;
  const Decision d = b.decide(req);
  CHECK(d.kase == DecisionCase::Nearest);
  CHECK(d.restricted.empty());
  CHECK(d.action == 2);  // right, towards (3, 6)
  CHECK(d.target == Cell{3, 4});
}

TEST_CASE("nearest_unallocated's ring search gives the linear scan's answer", "[decision]") {
  Rng rng(19);
  for (int trial = 0; trial < 2000; ++trial) {
    const Grid g(5 + rng.uniform() * 150, 5 + rng.uniform() * 150, 4.5);
    CellSet map(g.cells());
    const double fill = rng.uniform();
    for (int c = 0; c < g.cells(); ++c)
      if (rng.uniform() < fill) map.set(c);
    std::vector<NeighbourView> nb;
    for (int k = 0; k < 4; ++k)
      nb.push_back(NeighbourView{k, kNoCell, g.cell(static_cast<int>(rng.below(static_cast<std::uint64_t>(g.cells())))), &map});
    // Positions inside, on cell borders and a little outside the area.
    Vec2 p(rng.uniform() * 1.2 * g.width() - 0.1 * g.width(), rng.uniform() * 1.2 * g.height() - 0.1 * g.height());
    if (trial % 5 == 0) p = Vec2(g.cell_width() * static_cast<double>(rng.below(4)), g.cell_height() * 2);
    Cell want = kNoCell;
    double best = INFINITY;
    for (int i = 0; i < g.cells(); ++i) {
      const Cell c = g.cell(i);
      bool taken = map.test(i);
      for (const auto& v : nb) taken = taken || v.next == c;
      if (taken) continue;
      const double d2 = (g.centre(c) - p).squaredNorm();
      if (d2 < best) {
        best = d2;
        want = c;
      }
    }
    INFO("trial " << trial);
    CHECK(nearest_unallocated(g, map, nb.data(), 4, p) == want);
  }
}
