#include "uavcov/actions.h"

namespace uavcov {
namespace {
//                            -  1  2   3   4   5   6  7  8  9
constexpr int kDrow[10] = {0, 0, 0, -1, -1, -1, 0, 1, 1, 1};
constexpr int kDcol[10] = {0, 0, 1, 1, 0, -1, -1, -1, 0, 1};
}  // namespace

int action_drow(int a) { return kDrow[a]; }
int action_dcol(int a) { return kDcol[a]; }

Cell apply_action(Cell c, int a) { return Cell{c.row + kDrow[a], c.col + kDcol[a]}; }

int action_between(Cell from, Cell to) {
  for (int a = 1; a <= kActions; ++a)
    if (apply_action(from, a) == to) return a;
  return 0;
}

ActionSet boundary_actions(const Grid& g, Cell c) {
  ActionSet s;
  for (int a = 1; a <= kActions; ++a)
    if (g.contains(apply_action(c, a))) s.add(a);
  return s;
}

}  // namespace uavcov
