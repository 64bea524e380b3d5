#include "uavcov/grid.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace uavcov {

Grid::Grid(double width, double height, double sensing_radius)
    : m_(width),
      n_(height),
      k_(static_cast<int>(std::ceil(height / (std::sqrt(2.0) * sensing_radius)))),
      l_(static_cast<int>(std::ceil(width / (std::sqrt(2.0) * sensing_radius)))) {
  if (!(k_ >= 1 && l_ >= 1) || static_cast<long long>(k_) * l_ > kMaxCells)
    throw std::invalid_argument("Grid: bad dimensions (validate the scenario first)");
  centres_.reserve(static_cast<std::size_t>(k_ * l_));
  for (int i = 0; i < k_ * l_; ++i) {
    const Cell c = cell(i);
    centres_.emplace_back((c.col + 0.5) * cell_width(), n_ - (c.row + 0.5) * cell_height());
  }
}

Cell Grid::index_of_centre(Vec2 gamma) const {
  // (4.2) x = (n - y_γ) / (n / k) - 0.5 (the row); (4.3) y = x_γ / (m / l) - 0.5 (the column).
  const double row = (n_ - gamma.y()) / (n_ / k_) - 0.5;
  const double col = gamma.x() / (m_ / l_) - 0.5;
  return Cell{static_cast<int>(std::lround(row)), static_cast<int>(std::lround(col))};
}

Cell Grid::nearest(Vec2 p) const {
  const int row = static_cast<int>(std::floor((n_ - p.y()) / cell_height()));
  const int col = static_cast<int>(std::floor(p.x() / cell_width()));
  return Cell{std::clamp(row, 0, k_ - 1), std::clamp(col, 0, l_ - 1)};
}

int CellSet::count() const {
  int c = 0;
  for (auto w : words_) c += __builtin_popcountll(w);
  return c;
}

void CellSet::unite(const CellSet& other) {
  for (std::size_t i = 0; i < words_.size(); ++i) words_[i] |= other.words_[i];
}

double t_min_single(const Grid& g, double v_max) {
  const double k = g.rows(), l = g.cols(), m = g.width(), n = g.height();
  // (4.8): back-and-forth paths with horizontal or vertical main legs.
  const double horizontal = (l - 1) * m * k / (l * v_max) + (k - 1) * n / (k * v_max);
  const double vertical = (k - 1) * n * l / (k * v_max) + (l - 1) * m / (l * v_max);
  return std::min(horizontal, vertical);
}

double t_min(const Grid& g, int agents, double v_max) { return t_min_single(g, v_max) / agents; }

}  // namespace uavcov
