#include <catch2/catch.hpp>

#include "helpers.h"
#include <initializer_list>

#include "uavcov/actions.h"

using namespace uavcov;
using uavcov::test::set_of;

TEST_CASE("actions follow Figure 4.1: 5 4 3 / 6 1 2 / 7 8 9", "[actions]") {
  const Cell c{3, 3};
  CHECK(apply_action(c, 1) == Cell{3, 3});
  CHECK(apply_action(c, 2) == Cell{3, 4});
  CHECK(apply_action(c, 3) == Cell{2, 4});
  CHECK(apply_action(c, 4) == Cell{2, 3});
  CHECK(apply_action(c, 5) == Cell{2, 2});
  CHECK(apply_action(c, 6) == Cell{3, 2});
  CHECK(apply_action(c, 7) == Cell{4, 2});
  CHECK(apply_action(c, 8) == Cell{4, 3});
  CHECK(apply_action(c, 9) == Cell{4, 4});
  for (int a = 1; a <= 9; ++a) CHECK(action_between(c, apply_action(c, a)) == a);
  CHECK(action_between(c, Cell{5, 5}) == 0);
  CHECK(kDiagonal == set_of({3, 5, 7, 9}));
  CHECK(kHorizontalVertical == set_of({2, 4, 6, 8}));
  CHECK(is_diagonal(3));
  CHECK_FALSE(is_diagonal(1));
}

TEST_CASE("boundary reduction (§4.3) at every corner and edge", "[actions]") {
  const Grid g(50, 50, 4.5);  // 8 x 8
  // The thesis' two examples.
  CHECK(boundary_actions(g, Cell{0, 0}) == set_of({1, 2, 8, 9}));
  CHECK(boundary_actions(g, Cell{7, 3}) == set_of({1, 2, 3, 4, 5, 6}));
  // The other corners and edges by the same idea.
  CHECK(boundary_actions(g, Cell{0, 7}) == set_of({1, 6, 7, 8}));
  CHECK(boundary_actions(g, Cell{7, 0}) == set_of({1, 2, 3, 4}));
  CHECK(boundary_actions(g, Cell{7, 7}) == set_of({1, 4, 5, 6}));
  CHECK(boundary_actions(g, Cell{0, 3}) == set_of({1, 2, 6, 7, 8, 9}));
  CHECK(boundary_actions(g, Cell{3, 0}) == set_of({1, 2, 3, 4, 8, 9}));
  CHECK(boundary_actions(g, Cell{3, 7}) == set_of({1, 4, 5, 6, 7, 8}));
  CHECK(boundary_actions(g, Cell{3, 3}) == ActionSet::all());
  // A 2-row grid: every cell is on the top or the bottom edge.
  const Grid thin(50, 8, 4.5);
  REQUIRE(thin.rows() == 2);
  CHECK(boundary_actions(thin, Cell{0, 3}) == set_of({1, 2, 6, 7, 8, 9}));
  CHECK(boundary_actions(thin, Cell{1, 3}) == set_of({1, 2, 3, 4, 5, 6}));
}
