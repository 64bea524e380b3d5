// The γ-information map (§3.3): the m x n area decomposed into k x l cells whose centres are
// the γ points. Rows are counted from the top (y = n is row 0), columns from the left
// (docs/readings.md 2), so (4.2)-(4.3) map a centre to (row, col).
#pragma once
#include <algorithm>
#include <cstdint>
#include <vector>

#include "uavcov/geometry.h"

namespace uavcov {

struct Cell {
  int row = -1;  // -1, -1: "no cell" (an agent out of range in the state (4.1))
  int col = -1;
  bool valid() const { return row >= 0 && col >= 0; }
  friend bool operator==(Cell a, Cell b) { return a.row == b.row && a.col == b.col; }
  friend bool operator!=(Cell a, Cell b) { return !(a == b); }
};
constexpr Cell kNoCell{-1, -1};

class Grid {
 public:
  // A state key stores index + 1 of a γ point in 16 bits (qtable.h): 65535 cells at most.
  static constexpr int kMaxCells = (1 << 16) - 1;

  // (3.13): k = ceil(n / (sqrt 2 r_s)) rows, l = ceil(m / (sqrt 2 r_s)) columns.
  Grid(double width, double height, double sensing_radius);

  int rows() const { return k_; }     // k
  int cols() const { return l_; }     // l
  int cells() const { return k_ * l_; }
  double width() const { return m_; }
  double height() const { return n_; }
  double cell_width() const { return m_ / l_; }   // m / l
  double cell_height() const { return n_ / k_; }  // n / k

  bool contains(Cell c) const { return c.row >= 0 && c.row < k_ && c.col >= 0 && c.col < l_; }
  int index(Cell c) const { return c.row * l_ + c.col; }
  Cell cell(int index) const { return Cell{index / l_, index % l_}; }

  // The γ point of a cell: x = (col + 0.5) m / l, y = n - (row + 0.5) n / k.
  const Vec2& centre(Cell c) const { return centres_[static_cast<std::size_t>(index(c))]; }
  // (4.2)-(4.3) applied to a γ point; exact for centres (rounded to the nearest index).
  Cell index_of_centre(Vec2 gamma) const;
  // The cell containing a position (the closest γ point), clamped into the area.
  Cell nearest(Vec2 p) const;

 private:
  double m_, n_;
  int k_, l_;
  std::vector<Vec2> centres_;  // by cell index
};

// A set of γ cells as a bit map: the γ-information map m_i (1 = covered) and similar sets.
class CellSet {
 public:
  CellSet() = default;
  explicit CellSet(int cells) : bits_(cells), words_(static_cast<std::size_t>((cells + 63) / 64), 0) {}

  int size() const { return bits_; }
  bool test(int i) const { return (words_[static_cast<std::size_t>(i) >> 6] >> (i & 63)) & 1U; }
  void set(int i) { words_[static_cast<std::size_t>(i) >> 6] |= std::uint64_t{1} << (i & 63); }
  void clear() { std::fill(words_.begin(), words_.end(), 0); }
  int count() const;
  bool full() const { return count() == bits_; }
  // Fusion (3.14): m_i <- 1_{R+}(m_i + m_j), i.e. a bitwise or.
  void unite(const CellSet& other);
  const std::vector<std::uint64_t>& words() const { return words_; }
  std::vector<std::uint64_t>& words() { return words_; }
  friend bool operator==(const CellSet& a, const CellSet& b) { return a.bits_ == b.bits_ && a.words_ == b.words_; }

 private:
  int bits_ = 0;
  std::vector<std::uint64_t> words_;
};

// T^s_min (4.8) and T_min (4.9) for a grid, N agents and |v_max|.
double t_min_single(const Grid& g, double v_max);
double t_min(const Grid& g, int agents, double v_max);

}  // namespace uavcov
