#include "uavcov/sweep.h"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <functional>
#include <limits>
#include <queue>
#include <stdexcept>
#include <string>
#include <tuple>

#include "uavcov/actions.h"

namespace uavcov {

namespace {

int d2(const Grid& g, int a, int b) {
  const Cell x = g.cell(a), y = g.cell(b);
  return (x.row - y.row) * (x.row - y.row) + (x.col - y.col) * (x.col - y.col);
}

// The 4-neighbours of cell i, in a fixed order (up, left, right, down); -1 outside.
std::array<int, 4> four(const Grid& g, int i) {
  const Cell c = g.cell(i);
  return {c.row > 0 ? i - g.cols() : -1, c.col > 0 ? i - 1 : -1, c.col + 1 < g.cols() ? i + 1 : -1,
          c.row + 1 < g.rows() ? i + g.cols() : -1};
}

// Step 2 of divide_area, from whatever `d.owner` already holds (-1: free): the smallest
// region claims its free 4-neighbour closest to its seed until nothing is free.
void grow(const Grid& g, Division& d, const std::vector<char>& alive) {
  const int n = static_cast<int>(alive.size());
  using Candidate = std::pair<int, int>;  // (squared distance to the seed, cell index)
  std::vector<std::priority_queue<Candidate, std::vector<Candidate>, std::greater<>>> frontier(
      static_cast<std::size_t>(n));
  std::vector<int> size(static_cast<std::size_t>(n), 0);
  for (int c = 0; c < g.cells(); ++c) {
    const int a = d.owner[static_cast<std::size_t>(c)];
    if (a < 0) continue;
    ++size[static_cast<std::size_t>(a)];
    for (int b : four(g, c))
      if (b >= 0 && d.owner[static_cast<std::size_t>(b)] < 0)
        frontier[static_cast<std::size_t>(a)].push({d2(g, b, d.seeds[static_cast<std::size_t>(a)]), b});
  }
  using Turn = std::pair<int, int>;  // (region size, agent)
  std::priority_queue<Turn, std::vector<Turn>, std::greater<>> turns;
  for (int a = 0; a < n; ++a)
    if (alive[static_cast<std::size_t>(a)] && !frontier[static_cast<std::size_t>(a)].empty())
      turns.push({size[static_cast<std::size_t>(a)], a});
  while (!turns.empty()) {
    const int a = turns.top().second;
    turns.pop();
    auto& f = frontier[static_cast<std::size_t>(a)];
    while (!f.empty() && d.owner[static_cast<std::size_t>(f.top().second)] >= 0) f.pop();
    if (f.empty()) continue;  // enclosed: it cannot grow any more
    const int c = f.top().second;
    f.pop();
    d.owner[static_cast<std::size_t>(c)] = a;
    ++size[static_cast<std::size_t>(a)];
    for (int b : four(g, c))
      if (b >= 0 && d.owner[static_cast<std::size_t>(b)] < 0) f.push({d2(g, b, d.seeds[static_cast<std::size_t>(a)]), b});
    turns.push({size[static_cast<std::size_t>(a)], a});
  }
}

// The cells of a region whose removal leaves it connected and not empty: not its
// articulation points (its seed may go: the seed stays the point its distances are measured
// from). Tarjan's low-link, iterative (a region may hold tens of thousands of cells), from
// any cell of the region; the work is the region's size.
class Articulation {
 public:
  explicit Articulation(int cells)
      : order_(static_cast<std::size_t>(cells), -1), low_(static_cast<std::size_t>(cells), 0), cut_(static_cast<std::size_t>(cells), 0) {}

  // Sets removable[c] for every cell c of the region holding `start`; returns those cells.
  const std::vector<int>& region(const Grid& g, const Division& d, int start, std::vector<char>& removable) {
    const int a = d.owner[static_cast<std::size_t>(start)];
    touched_.clear();
    stack_.assign(1, Frame{start, -1, 0});
    int counter = 0, root_children = 0;
    visit(start, counter);
    while (!stack_.empty()) {
      Frame& f = stack_.back();
      if (f.next < 4) {
        const int b = four(g, f.cell)[static_cast<std::size_t>(f.next++)];
        if (b < 0 || d.owner[static_cast<std::size_t>(b)] != a || b == f.parent) continue;
        if (order_[static_cast<std::size_t>(b)] >= 0) {
          low_[static_cast<std::size_t>(f.cell)] = std::min(low_[static_cast<std::size_t>(f.cell)], order_[static_cast<std::size_t>(b)]);
          continue;
        }
        if (f.cell == start) ++root_children;
        const int parent = f.cell;  // f dangles once the stack grows
        visit(b, counter);
        stack_.push_back({b, parent, 0});
        continue;
      }
      const int c = f.cell, parent = f.parent;
      stack_.pop_back();
      if (parent < 0) continue;
      low_[static_cast<std::size_t>(parent)] = std::min(low_[static_cast<std::size_t>(parent)], low_[static_cast<std::size_t>(c)]);
      if (parent != start && low_[static_cast<std::size_t>(c)] >= order_[static_cast<std::size_t>(parent)])
        cut_[static_cast<std::size_t>(parent)] = 1;
    }
    if (root_children > 1) cut_[static_cast<std::size_t>(start)] = 1;
    for (int c : touched_) {
      removable[static_cast<std::size_t>(c)] = counter > 1 && !cut_[static_cast<std::size_t>(c)];
      order_[static_cast<std::size_t>(c)] = -1;
      cut_[static_cast<std::size_t>(c)] = 0;
    }
    return touched_;
  }

 private:
  struct Frame {
    int cell, parent, next;  // next: which of the four neighbours to look at next
  };
  void visit(int c, int& counter) {
    order_[static_cast<std::size_t>(c)] = low_[static_cast<std::size_t>(c)] = counter++;
    touched_.push_back(c);
  }
  std::vector<int> order_, low_;
  std::vector<char> cut_;
  std::vector<Frame> stack_;
  std::vector<int> touched_;
};

// Step 3 of divide_area: while the largest and smallest regions differ by two cells or more,
// a chain of regions L -> A -> ... -> S each hands the next one a boundary cell (one that
// leaves it connected, the one closest to the receiver's seed): L shrinks by one, S grows by
// one, the regions between keep their size, and every region stays connected. The chain is
// the shortest (breadth first, lower ids first) from the largest region that has one to the
// smallest region it can reach.
void balance(const Grid& g, Division& d, int agents) {
  const int cells = g.cells();
  std::vector<int> size = region_sizes(d, agents);
  std::vector<char> removable(static_cast<std::size_t>(cells), 0), done(static_cast<std::size_t>(cells), 0);
  Articulation art(cells);
  std::vector<std::vector<int>> gives(static_cast<std::size_t>(agents));  // x -> the regions x can give a cell to
  std::vector<std::vector<int>> members(static_cast<std::size_t>(agents));  // x -> its cells (this pass)
  // The removable cell of x next to y closest to y's seed (ties: the lower index); -1: none.
  auto best_cell = [&](int x, int y, const std::vector<int>& of_x) {
    int best = -1, best_d = std::numeric_limits<int>::max();
    for (int c : of_x) {
      if (d.owner[static_cast<std::size_t>(c)] != x || !removable[static_cast<std::size_t>(c)]) continue;
      bool touches = false;
      for (int b : four(g, c)) touches = touches || (b >= 0 && d.owner[static_cast<std::size_t>(b)] == y);
      if (!touches) continue;
      const int dist = d2(g, c, d.seeds[static_cast<std::size_t>(y)]);
      if (dist < best_d || (dist == best_d && c < best)) {
        best_d = dist;
        best = c;
      }
    }
    return best;
  };
  for (int guard = 0; guard < cells * 2; ++guard) {
    int lo = std::numeric_limits<int>::max(), hi = 0;
    for (int a = 0; a < agents; ++a)
      if (d.seeds[static_cast<std::size_t>(a)] >= 0) {
        lo = std::min(lo, size[static_cast<std::size_t>(a)]);
        hi = std::max(hi, size[static_cast<std::size_t>(a)]);
      }
    if (hi - lo <= 1) return;
    std::fill(done.begin(), done.end(), 0);
    for (auto& m : members) m.clear();
    for (int c = 0; c < cells; ++c) {
      if (done[static_cast<std::size_t>(c)]) continue;
      const int x = d.owner[static_cast<std::size_t>(c)];
      const std::vector<int>& region = art.region(g, d, c, removable);
      for (int r : region) {
        done[static_cast<std::size_t>(r)] = 1;
        members[static_cast<std::size_t>(x)].push_back(r);
      }
    }
    for (auto& gv : gives) gv.clear();
    for (int c = 0; c < cells; ++c) {
      if (!removable[static_cast<std::size_t>(c)]) continue;
      const int x = d.owner[static_cast<std::size_t>(c)];
      for (int b : four(g, c)) {
        const int y = b >= 0 ? d.owner[static_cast<std::size_t>(b)] : x;
        if (y != x) gives[static_cast<std::size_t>(x)].push_back(y);
      }
    }
    for (auto& gv : gives) {
      std::sort(gv.begin(), gv.end());
      gv.erase(std::unique(gv.begin(), gv.end()), gv.end());
    }
    // Sources, largest first (ties: the lower id).
    std::vector<int> sources;
    for (int a = 0; a < agents; ++a)
      if (d.seeds[static_cast<std::size_t>(a)] >= 0 && size[static_cast<std::size_t>(a)] >= lo + 2) sources.push_back(a);
    std::stable_sort(sources.begin(), sources.end(),
                     [&](int x, int y) { return size[static_cast<std::size_t>(x)] > size[static_cast<std::size_t>(y)]; });
    std::vector<int> chain;
    std::vector<int> from(static_cast<std::size_t>(agents));
    for (int src : sources) {
      std::fill(from.begin(), from.end(), -2);
      std::vector<int> queue{src};
      from[static_cast<std::size_t>(src)] = -1;
      int target = -1;
      for (std::size_t q = 0; q < queue.size(); ++q) {
        const int x = queue[q];
        if (x != src && size[static_cast<std::size_t>(x)] <= size[static_cast<std::size_t>(src)] - 2 &&
            (target < 0 || size[static_cast<std::size_t>(x)] < size[static_cast<std::size_t>(target)]))
          target = x;
        for (int y : gives[static_cast<std::size_t>(x)])
          if (from[static_cast<std::size_t>(y)] == -2) {
            from[static_cast<std::size_t>(y)] = x;
            queue.push_back(y);
          }
      }
      if (target < 0) continue;
      for (int x = target; x >= 0; x = from[static_cast<std::size_t>(x)]) chain.push_back(x);
      std::reverse(chain.begin(), chain.end());
      break;
    }
    if (chain.empty()) return;  // no region can pass a cell towards a smaller one
    int received = -1;           // the cell the current giver just got
    for (std::size_t k = 0; k + 1 < chain.size(); ++k) {
      const int x = chain[k], y = chain[k + 1];
      auto& of_x = members[static_cast<std::size_t>(x)];
      if (received >= 0) {  // x just received a cell: its removable cells may have changed
        of_x.push_back(received);
        art.region(g, d, received, removable);
      }
      const int c = best_cell(x, y, of_x);
      if (c < 0) break;  // the chain broke here: x keeps what it got; the next pass goes on
      d.owner[static_cast<std::size_t>(c)] = y;
      --size[static_cast<std::size_t>(x)];
      ++size[static_cast<std::size_t>(y)];
      received = c;
    }
  }
}

}  // namespace

std::vector<int> region_sizes(const Division& d, int agents) {
  std::vector<int> size(static_cast<std::size_t>(agents), 0);
  for (int a : d.owner)
    if (a >= 0 && a < agents) ++size[static_cast<std::size_t>(a)];
  return size;
}

bool region_connected(const Grid& g, const Division& d, int agent) {
  int start = -1, size = 0;
  for (int c = 0; c < g.cells(); ++c)
    if (d.owner[static_cast<std::size_t>(c)] == agent) {
      if (start < 0) start = c;
      ++size;
    }
  if (start < 0) return true;
  std::vector<char> removable(static_cast<std::size_t>(g.cells()), 0);
  return static_cast<int>(Articulation(g.cells()).region(g, d, start, removable).size()) == size;
}

Division divide_area(const Grid& g, const std::vector<Vec2>& starts, const std::vector<char>& alive) {
  const int n = static_cast<int>(starts.size());
  if (static_cast<int>(alive.size()) != n)
    throw std::invalid_argument("divide_area: " + std::to_string(alive.size()) + " alive flags for " +
                                std::to_string(n) + " agents");
  Division d;
  d.owner.assign(static_cast<std::size_t>(g.cells()), -1);
  d.seeds.assign(static_cast<std::size_t>(n), -1);
  int living = 0;
  for (int a = 0; a < n; ++a) {
    if (!alive[static_cast<std::size_t>(a)]) continue;
    ++living;
    const int want = g.index(g.nearest(starts[static_cast<std::size_t>(a)]));
    int seed = -1;
    for (int c = 0, best = std::numeric_limits<int>::max(); c < g.cells(); ++c) {
      if (d.owner[static_cast<std::size_t>(c)] >= 0) continue;
      const int dist = d2(g, c, want);
      if (dist < best) {
        best = dist;
        seed = c;
      }
    }
    if (seed < 0) continue;  // more agents than cells: this one has no region
    d.seeds[static_cast<std::size_t>(a)] = seed;
    d.owner[static_cast<std::size_t>(seed)] = a;
  }
  if (living == 0) throw std::invalid_argument("divide_area: no agent is alive");
  grow(g, d, alive);
  balance(g, d, n);
  return d;
}

Division redivide_area(const Grid& g, const Division& base, const std::vector<char>& alive) {
  Division d = base;
  bool any = false;
  for (std::size_t a = 0; a < alive.size(); ++a) {
    if (alive[a]) {
      any = any || d.seeds[a] >= 0;
      continue;
    }
    d.seeds[a] = -1;
  }
  if (!any) throw std::invalid_argument("redivide_area: no agent with a region is alive");
  for (int& o : d.owner)
    if (o >= 0 && !alive[static_cast<std::size_t>(o)]) o = -1;
  grow(g, d, alive);
  return d;
}

std::vector<Cell> boustrophedon(const Grid& g, const std::vector<int>& region, Cell from) {
  std::vector<Cell> best_path;
  long best_cost = std::numeric_limits<long>::max();
  for (int variant = 0; variant < 8; ++variant) {
    const bool by_cols = variant >= 4, lanes_reversed = (variant & 2) != 0, first_reversed = (variant & 1) != 0;
    // (lane, position along the lane) of each cell, lanes in travel order.
    std::vector<std::pair<int, int>> keyed;
    keyed.reserve(region.size());
    for (int i : region) {
      const Cell c = g.cell(i);
      int lane = by_cols ? c.col : c.row;
      if (lanes_reversed) lane = (by_cols ? g.cols() : g.rows()) - 1 - lane;
      keyed.emplace_back(lane, by_cols ? c.row : c.col);
    }
    std::sort(keyed.begin(), keyed.end());
    // Alternate the direction from one lane that holds cells to the next.
    std::vector<Cell> path;
    path.reserve(keyed.size());
    int lane_count = 0;
    for (std::size_t k = 0; k < keyed.size();) {
      std::size_t e = k;
      while (e < keyed.size() && keyed[e].first == keyed[k].first) ++e;
      const bool reversed = ((lane_count & 1) != 0) != first_reversed;
      for (std::size_t m = 0; m < e - k; ++m) {
        const auto& [lane_key, along] = keyed[reversed ? e - 1 - m : k + m];
        const int lane = lanes_reversed ? (by_cols ? g.cols() : g.rows()) - 1 - lane_key : lane_key;
        path.push_back(by_cols ? Cell{along, lane} : Cell{lane, along});
      }
      ++lane_count;
      k = e;
    }
    long cost = 0;
    Cell at = from;
    for (const Cell& c : path) {
      cost += std::max(std::abs(c.row - at.row), std::abs(c.col - at.col));
      at = c;
    }
    if (cost < best_cost) {
      best_cost = cost;
      best_path = std::move(path);
    }
  }
  return best_path;
}

namespace {
// Every agent of one process computes the same division from the same inputs (in-process,
// all N of them): the last one is kept, per thread, and handed out again. A pure function's
// memo: the result is the same with or without it.
struct DivisionMemo {
  double width = -1, height = -1;
  int rows = -1, cols = -1;
  std::vector<Vec2> starts;
  std::vector<char> alive;
  std::vector<int> base_owner, base_seeds;  // redivide_area's input
  Division result;
  bool same_grid(const Grid& g) const {
    return width == g.width() && height == g.height() && rows == g.rows() && cols == g.cols();
  }
  void set_grid(const Grid& g) {
    width = g.width();
    height = g.height();
    rows = g.rows();
    cols = g.cols();
  }
};

const Division& divide_memo(const Grid& g, const std::vector<Vec2>& starts, const std::vector<char>& alive) {
  thread_local DivisionMemo m;
  if (!(m.same_grid(g) && m.starts == starts && m.alive == alive)) {
    m.result = divide_area(g, starts, alive);
    m.set_grid(g);
    m.starts = starts;
    m.alive = alive;
  }
  return m.result;
}

const Division& redivide_memo(const Grid& g, const Division& base, const std::vector<char>& alive) {
  thread_local DivisionMemo m;
  if (!(m.same_grid(g) && m.base_owner == base.owner && m.base_seeds == base.seeds && m.alive == alive)) {
    m.result = redivide_area(g, base, alive);
    m.set_grid(g);
    m.base_owner = base.owner;
    m.base_seeds = base.seeds;
    m.alive = alive;
  }
  return m.result;
}
}  // namespace

void SweepPolicy::reset_team(const std::vector<Vec2>& starts, const std::vector<char>& alive) {
  alive_start_ = alive.empty() ? std::vector<char>(starts.size(), 1) : alive;
  base_ = divide_memo(*grid_, starts, alive_start_);
  current_ = base_;
  alive_now_ = alive_start_;
  path_.clear();
  cursor_ = 0;
  started_ = false;
  redivisions_ = 0;
}

int SweepPolicy::select(const DecisionContext& ctx) { return pick_tied(ctx.restricted, TieBreak::LowestAction); }

Decision SweepPolicy::plan(const DecisionContext& ctx, const DecisionRequest& req) {
  const Grid& g = *grid_;
  if (base_.owner.empty()) throw std::logic_error("SweepPolicy: asked to decide before reset_team()");
  if (req.alive != nullptr && *req.alive != alive_now_) {
    alive_now_ = *req.alive;
    for (std::size_t a = 0; a < alive_now_.size(); ++a) alive_now_[a] = alive_now_[a] && alive_start_[a];
    current_ = redivide_memo(g, base_, alive_now_);
    started_ = false;
    ++redivisions_;
  }
  if (!started_) {  // the path from where the agent is now
    std::vector<int> region;
    for (int c = 0; c < g.cells(); ++c)
      if (current_.owner[static_cast<std::size_t>(c)] == agent_) region.push_back(c);
    path_ = boustrophedon(g, region, ctx.current);
    cursor_ = 0;
    started_ = true;
  }
  while (cursor_ < path_.size() && ctx.map->test(g.index(path_[cursor_]))) ++cursor_;
  return planned_step(g, ctx, req, cursor_ < path_.size() ? path_[cursor_] : kNoCell);
}

}  // namespace uavcov
