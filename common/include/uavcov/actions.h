// The nine actions of Figure 4.1 (docs/readings.md 1):
//
//     5 4 3        1 stay, 2 right, 3 up-right, 4 up, 5 up-left,
//     6 1 2        6 left, 7 down-left, 8 down, 9 down-right.
//     7 8 9
//
// "Up" is towards y = n, i.e. row - 1 (rows are counted from the top).
#pragma once
#include <cstdint>

#include "uavcov/grid.h"

namespace uavcov {

constexpr int kActions = 9;  // actions are numbered 1..9

// A set of actions as bits 1..9 of a 16-bit word (bit 0 unused).
class ActionSet {
 public:
  constexpr ActionSet() = default;
  constexpr explicit ActionSet(std::uint16_t bits) : bits_(bits) {}
  static constexpr ActionSet all() { return ActionSet(0x3FE); }
  constexpr bool has(int a) const { return (bits_ >> a) & 1U; }
  constexpr void add(int a) { bits_ = static_cast<std::uint16_t>(bits_ | (1U << a)); }
  constexpr void remove(int a) { bits_ = static_cast<std::uint16_t>(bits_ & ~(1U << a)); }
  constexpr bool empty() const { return bits_ == 0; }
  int size() const { return __builtin_popcount(bits_); }
  constexpr std::uint16_t bits() const { return bits_; }
  constexpr ActionSet operator&(ActionSet o) const { return ActionSet(static_cast<std::uint16_t>(bits_ & o.bits_)); }
  friend constexpr bool operator==(ActionSet a, ActionSet b) { return a.bits_ == b.bits_; }
  friend constexpr bool operator!=(ActionSet a, ActionSet b) { return a.bits_ != b.bits_; }

 private:
  std::uint16_t bits_ = 0;
};

// Diagonal actions {3, 5, 7, 9}; horizontal/vertical actions {2, 4, 6, 8}.
constexpr ActionSet kDiagonal{(1U << 3) | (1U << 5) | (1U << 7) | (1U << 9)};
constexpr ActionSet kHorizontalVertical{(1U << 2) | (1U << 4) | (1U << 6) | (1U << 8)};

constexpr bool is_diagonal(int a) { return kDiagonal.has(a); }
int action_drow(int a);
int action_dcol(int a);
// The cell reached by action a from cell c (may lie outside the grid).
Cell apply_action(Cell c, int a);
// The action leading from `from` to the adjacent (or same) cell `to`; 0 if not adjacent.
int action_between(Cell from, Cell to);
// §4.3: the actions whose target lies inside the grid (top-left corner -> {1,2,8,9}).
ActionSet boundary_actions(const Grid& g, Cell c);

}  // namespace uavcov
