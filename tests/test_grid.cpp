#include <catch2/catch.hpp>
#include <cmath>

#include "uavcov/grid.h"

using namespace uavcov;

TEST_CASE("(3.13) gives k rows from n and l columns from m", "[grid]") {
  const Grid paper(50, 50, 4.5);
  CHECK(paper.rows() == 8);  // ceil(50 / 6.364) = ceil(7.857)
  CHECK(paper.cols() == 8);
  // Non-square: m = 100 wide, n = 30 high: k = ceil(30 / 6.364) = 5, l = ceil(100 / 6.364) = 16.
  const Grid wide(100, 30, 4.5);
  CHECK(wide.rows() == 5);
  CHECK(wide.cols() == 16);
  CHECK(wide.cell_width() == Approx(6.25));
  CHECK(wide.cell_height() == Approx(6.0));
  // Exactly on a multiple: n / (sqrt 2 r_s) = 2 gives k = 2.
  const Grid exact(2 * std::sqrt(2.0) * 3, 2 * std::sqrt(2.0) * 3, 3);
  CHECK(exact.rows() == 2);
}

TEST_CASE("centres and (4.2)-(4.3) round trip, row 0 is the top", "[grid]") {
  const Grid g(50, 50, 4.5);
  CHECK(g.centre(Cell{0, 0}) == Vec2(3.125, 46.875));
  CHECK(g.centre(Cell{7, 7}) == Vec2(46.875, 3.125));
  CHECK(g.centre(Cell{2, 5}) == Vec2(34.375, 34.375));
  const Grid wide(100, 30, 4.5);
  CHECK(wide.centre(Cell{4, 15}).isApprox(Vec2(96.875, 3.0)));
  for (const Grid* gr : {&g, &wide}) {
    for (int i = 0; i < gr->cells(); ++i) {
      const Cell c = gr->cell(i);
      REQUIRE(gr->index(c) == i);
      REQUIRE(gr->index_of_centre(gr->centre(c)) == c);
      REQUIRE(gr->nearest(gr->centre(c)) == c);
    }
  }
  // (4.2) by hand: x = (n - y) / (n / k) - 0.5 = (50 - 46.875) / 6.25 - 0.5 = 0.
  CHECK(g.index_of_centre(Vec2(3.125, 46.875)) == Cell{0, 0});
  // Positions map to the cell that contains them, clamped at the border.
  CHECK(g.nearest(Vec2(0, 0)) == Cell{7, 0});
  CHECK(g.nearest(Vec2(50, 50)) == Cell{0, 7});
  CHECK(g.nearest(Vec2(6.3, 43.7)) == Cell{1, 1});
}

TEST_CASE("fusion (3.14) is the union of covered cells", "[grid]") {
  CellSet a(100), b(100);
  a.set(3);
  a.set(64);
  b.set(64);
  b.set(99);
  a.unite(b);
  CHECK(a.test(3));
  CHECK(a.test(64));
  CHECK(a.test(99));
  CHECK_FALSE(a.test(4));
  CHECK(a.count() == 3);
  CHECK_FALSE(a.full());
  CellSet f(3);
  f.set(0);
  f.set(1);
  f.set(2);
  CHECK(f.full());
}

TEST_CASE("T_min (4.8)-(4.9) is 131.25 s for the paper and hand-computed otherwise", "[grid]") {
  const Grid g(50, 50, 4.5);
  // (7 * 50 * 8) / 8 + (7 * 50) / 8 = 350 + 43.75 = 393.75; / 3 = 131.25.
  CHECK(t_min_single(g, 1.0) == Approx(393.75));
  CHECK(t_min(g, 3, 1.0) == Approx(131.25));
  // m = 100, n = 30, k = 5, l = 16: horizontal 15*100*5/16 + 4*30/5 = 492.75,
  // vertical 4*30*16/5 + 15*100/16 = 477.75: the vertical main path is shorter.
  const Grid wide(100, 30, 4.5);
  CHECK(t_min_single(wide, 1.0) == Approx(477.75));
  CHECK(t_min(wide, 3, 2.0) == Approx(477.75 / 2 / 3));
}
