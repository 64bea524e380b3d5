#include "uavcov/route.h"

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#include "uavcov/actions.h"
#include "uavcov/motion.h"
#include "uavcov/rng.h"
#include "uavcov/sweep.h"

namespace uavcov {

namespace {

constexpr int kNeverTicks = 1000000;  // a step the motion model does not finish (never taken)

// Ticks for a lone UAV at p, v to reach `target` (the reach test of (4.5)), flying it there.
int fly(const Motion& m, Vec2& p, Vec2& v, const Vec2& target) {
  const double eps2 = m.config().epsilon * m.config().epsilon;
  int t = 0;
  while ((p - target).squaredNorm() >= eps2) {
    m.integrate(p, v, m.tracking(p, v, target));
    if (++t >= 100000) return kNeverTicks;
  }
  return t;
}

int sign(int x) { return (x > 0) - (x < 0); }

}  // namespace

StepCosts::StepCosts(const Grid& g, const MotionConfig& mc) : grid_(g), motion_(mc), dt_(mc.dt) {
  const Motion m(mc);
  const double cw = g.cell_width(), ch = g.cell_height();
  // The centre of the cell (dr, dc) away from the origin's (rows grow downwards, y upwards).
  auto at = [&](int dr, int dc) { return Vec2(dc * cw, -dr * ch); };
  for (int prev = 0; prev <= kActions; ++prev)
    for (int move = 2; move <= kActions; ++move) {
      Vec2 p = Vec2::Zero(), v = Vec2::Zero();
      if (prev >= 2) {  // two steps of `prev` first, arriving at the origin as a route would
        const int dr = action_drow(prev), dc = action_dcol(prev);
        p = at(-2 * dr, -2 * dc);
        fly(m, p, v, at(-dr, -dc));
        fly(m, p, v, at(0, 0));
      }
      table_[static_cast<std::size_t>(prev)][static_cast<std::size_t>(move)] =
          fly(m, p, v, at(action_drow(move), action_dcol(move)));
    }
  // A step after "stay" (action 1) is one from rest.
  table_[1] = table_[0];
}

long StepCosts::hop(int prev, Cell from, Cell to, int& last) const {
  long t = 0;
  last = prev;
  Cell at = from;
  while (!(at == to)) {
    const int dr = sign(to.row - at.row), dc = sign(to.col - at.col);
    const Cell next{at.row + dr, at.col + dc};
    const int move = action_between(at, next);
    t += step(last, move);
    last = move;
    at = next;
  }
  return t;
}

int StepCosts::from_start(const Vec2& start, Cell c) const {
  const Motion m(motion_);
  Vec2 p = start, v = Vec2::Zero();
  return fly(m, p, v, grid_.centre(c));
}

long RoutePlan::makespan() const {
  long m = 0;
  for (long t : ticks) m = std::max(m, t);
  return m;
}

long route_ticks(const Grid& g, const StepCosts& c, const Vec2& start, const std::vector<int>& route) {
  if (route.empty()) return 0;
  long t = c.from_start(start, g.cell(route.front()));
  int prev = 0;
  for (std::size_t k = 1; k < route.size(); ++k) t += c.hop(prev, g.cell(route[k - 1]), g.cell(route[k]), prev);
  return t;
}

namespace {

// The local search of route.h over the routes of `agents` (each route's first cell fixed).
class Search {
 public:
  Search(const Grid& g, const StepCosts& c, const std::vector<Vec2>& starts, std::vector<std::vector<int>>& routes,
         std::vector<long>& ticks, std::vector<int> agents)
      : g_(g), c_(c), r_(routes), t_(ticks), agents_(std::move(agents)), start_ticks_(routes.size(), 0),
        f_(routes.size()), where_(static_cast<std::size_t>(g.cells())) {
    for (int a : agents_) {
      const auto k = static_cast<std::size_t>(a);
      start_ticks_[k] = r_[k].empty() ? 0 : c_.from_start(starts[k], g_.cell(r_[k].front()));
      refresh(a);
    }
  }

  // Passes over every move, each improving move taken as found, until a pass finds none or
  // `max_moves` were taken.
  void run(int max_moves) {
    index();
    int moves = 0;
    while (moves < max_moves) {
      const int made = relocate(max_moves - moves) + swap(max_moves - moves) + two_opt(max_moves - moves);
      if (made == 0) return;
      moves += made;
    }
  }

  // Iterated local search: `kicks` times, a few segments of the longest route moved at random
  // next to a near cell of another route (or its own), the search run again, and the result
  // kept only when its sorted prices are lexicographically smaller. The draws come from a
  // fixed stream: the plan stays a pure function of its inputs.
  void iterate(int kicks, int max_moves) {
    run(max_moves);
    Rng rng(derive_seed(0x5e7e'00a7'e000'0001ULL, static_cast<std::uint64_t>(g_.cells()), agents_.size()));
    for (int k = 0; k < kicks; ++k) {
      const std::vector<std::vector<int>> keep_r = r_;
      const std::vector<long> keep_t = t_;
      for (int m = 0; m < 3; ++m) kick(rng);
      run(max_moves);
      if (!smaller(t_, keep_t)) {
        r_ = keep_r;
        t_ = keep_t;
        for (int a : agents_) refresh(a);
      }
    }
  }

 private:
  struct Place {
    int agent, pos;
  };
  // Per route: P[k] the ticks until its UAV reaches its k-th cell, M[k] the step it arrives by.
  struct Prefix {
    std::vector<long> P;
    std::vector<int> M;
  };

  Prefix prefix(const std::vector<int>& route, long start_ticks) const {
    Prefix f;
    f.P.resize(route.size());
    f.M.resize(route.size());
    if (route.empty()) return f;
    f.P[0] = start_ticks;
    f.M[0] = 0;
    for (std::size_t k = 1; k < route.size(); ++k) {
      int m = f.M[k - 1];
      f.P[k] = f.P[k - 1] + c_.hop(m, g_.cell(route[k - 1]), g_.cell(route[k]), m);
      f.M[k] = m;
    }
    return f;
  }
  void refresh(int a) {
    const auto k = static_cast<std::size_t>(a);
    f_[k] = prefix(r_[k], start_ticks_[k]);
    t_[k] = r_[k].empty() ? 0 : f_[k].P.back();
  }
  // The price of R[0..i-1], then x (m cells, reversed if `rev`), then R[j..]; i >= 1.
  long join(const std::vector<int>& R, const Prefix& f, int i, const int* x, int m, bool rev, int j) const {
    long t = f.P[static_cast<std::size_t>(i - 1)];
    int prev = f.M[static_cast<std::size_t>(i - 1)];
    Cell at = g_.cell(R[static_cast<std::size_t>(i - 1)]);
    for (int k = 0; k < m; ++k) {
      const Cell nx = g_.cell(rev ? x[m - 1 - k] : x[k]);
      t += c_.hop(prev, at, nx, prev);
      at = nx;
    }
    const int L = static_cast<int>(R.size());
    if (j >= L) return t;
    int in = prev;
    const Cell rj = g_.cell(R[static_cast<std::size_t>(j)]);
    t += c_.hop(prev, at, rj, in);
    if (j + 1 < L) {
      // The rest of R as it was, but for its first step, which follows another step now.
      int unused;
      const Cell rk = g_.cell(R[static_cast<std::size_t>(j + 1)]);
      t += f.P[static_cast<std::size_t>(L - 1)] - f.P[static_cast<std::size_t>(j)] -
           c_.hop(f.M[static_cast<std::size_t>(j)], rj, rk, unused) + c_.hop(in, rj, rk, unused);
    }
    return t;
  }
  // Whether prices (a1, a2) -> (b1, b2) of the two changed routes (the same route: a2 = b2 = -1)
  // make the sorted price vector lexicographically smaller.
  static bool better(long a1, long a2, long b1, long b2) {
    const long ahi = std::max(a1, a2), alo = std::min(a1, a2), bhi = std::max(b1, b2), blo = std::min(b1, b2);
    return bhi < ahi || (bhi == ahi && blo < alo);
  }
  void index() {
    for (auto& w : where_) w.clear();
    for (int a : agents_) add(a);
  }
  void add(int a) {
    const auto& r = r_[static_cast<std::size_t>(a)];
    for (std::size_t p = 0; p < r.size(); ++p) where_[static_cast<std::size_t>(r[p])].push_back({a, static_cast<int>(p)});
  }
  // Cells within two cells of `c` (row-major order), each with its places on the routes.
  void near(int c, std::vector<Place>& out) const {
    const Cell x = g_.cell(c);
    for (int dr = -2; dr <= 2; ++dr)
      for (int dc = -2; dc <= 2; ++dc) {
        const Cell y{x.row + dr, x.col + dc};
        if (!g_.contains(y)) continue;
        for (const Place& pl : where_[static_cast<std::size_t>(g_.index(y))]) out.push_back(pl);
      }
  }
  // Routes a and b (maybe a == b) take their new cells.
  void take(int a, std::vector<int> na, int b, std::vector<int> nb) {
    for (int x : {a, b})
      for (int cell : r_[static_cast<std::size_t>(x)]) {
        auto& w = where_[static_cast<std::size_t>(cell)];
        w.erase(std::remove_if(w.begin(), w.end(), [&](const Place& pl) { return pl.agent == a || pl.agent == b; }), w.end());
      }
    r_[static_cast<std::size_t>(a)] = std::move(na);
    refresh(a);
    add(a);
    if (b != a) {
      r_[static_cast<std::size_t>(b)] = std::move(nb);
      refresh(b);
      add(b);
    }
  }

  // A segment of 1..3 cells moved, either way round, next to a cell near one of its ends.
  int relocate(int budget) {
    int made = 0;
    std::vector<Place> places;
    for (int a : agents_) {
      const auto ka = static_cast<std::size_t>(a);
      for (int len = 1; len <= 3; ++len)
        for (int i = 1; i + len <= static_cast<int>(r_[ka].size()); ++i) {
          if (made >= budget) return made;
          const std::vector<int>& A = r_[ka];
          const std::vector<int> seg(A.begin() + i, A.begin() + i + len);
          std::vector<int> rest(A.begin(), A.begin() + i);
          rest.insert(rest.end(), A.begin() + i + len, A.end());
          const long rest_t = join(A, f_[ka], i, nullptr, 0, false, i + len);
          const Prefix rest_f = prefix(rest, start_ticks_[ka]);
          places.clear();
          near(seg.front(), places);
          if (len > 1) near(seg.back(), places);
          bool done = false;
          for (const Place& pl : places) {
            if (done) break;
            const int b = pl.agent;
            const auto kb = static_cast<std::size_t>(b);
            if (b == a && pl.pos >= i && pl.pos < i + len) continue;  // inside the segment
            // The place's index in the route the segment goes into (its own route: without it).
            const int pos = b == a && pl.pos >= i + len ? pl.pos - len : pl.pos;
            const std::vector<int>& B = b == a ? rest : r_[kb];
            const Prefix& fb = b == a ? rest_f : f_[kb];
            for (int side = 0; side < 2 && !done; ++side) {
              const int at = pos + side;  // before (0) or after (1) the near cell
              if (at < 1 || at > static_cast<int>(B.size())) continue;
              for (int rev = 0; rev < 2 && !done; ++rev) {
                if (rev && len == 1) break;
                const long nb_t = join(B, fb, at, seg.data(), len, rev != 0, at);
                const bool ok = b == a ? better(t_[ka], -1, nb_t, -1) : better(t_[ka], t_[kb], rest_t, nb_t);
                if (!ok) continue;
                std::vector<int> nb(B.begin(), B.begin() + at);
                if (rev)
                  nb.insert(nb.end(), seg.rbegin(), seg.rend());
                else
                  nb.insert(nb.end(), seg.begin(), seg.end());
                nb.insert(nb.end(), B.begin() + at, B.end());
                if (b == a)
                  take(a, std::move(nb), a, {});
                else
                  take(a, rest, b, std::move(nb));
                done = true;
              }
            }
          }
          made += done;
        }
    }
    return made;
  }

  // Two cells of two routes exchanged (a cell for one near it).
  int swap(int budget) {
    int made = 0;
    std::vector<Place> places;
    for (int a : agents_) {
      const auto ka = static_cast<std::size_t>(a);
      for (int i = 1; i < static_cast<int>(r_[ka].size()); ++i) {
        if (made >= budget) return made;
        places.clear();
        near(r_[ka][static_cast<std::size_t>(i)], places);
        for (const Place& pl : places) {
          if (pl.agent == a || pl.pos < 1) continue;
          const auto kb = static_cast<std::size_t>(pl.agent);
          const int x = r_[ka][static_cast<std::size_t>(i)], y = r_[kb][static_cast<std::size_t>(pl.pos)];
          const long na_t = join(r_[ka], f_[ka], i, &y, 1, false, i + 1);
          const long nb_t = join(r_[kb], f_[kb], pl.pos, &x, 1, false, pl.pos + 1);
          if (!better(t_[ka], t_[kb], na_t, nb_t)) continue;
          std::vector<int> na = r_[ka], nb = r_[kb];
          na[static_cast<std::size_t>(i)] = y;
          nb[static_cast<std::size_t>(pl.pos)] = x;
          take(a, std::move(na), pl.agent, std::move(nb));
          ++made;
          break;
        }
      }
    }
    return made;
  }

  // A stretch of one route flown the other way (2-opt), of up to 40 cells.
  int two_opt(int budget) {
    int made = 0;
    for (int a : agents_) {
      const auto ka = static_cast<std::size_t>(a);
      const int n = static_cast<int>(r_[ka].size());
      for (int i = 1; i + 1 < n; ++i)
        for (int j = i + 1; j < n && j <= i + 40; ++j) {
          if (made >= budget) return made;
          const std::vector<int>& A = r_[ka];
          const long na_t = join(A, f_[ka], i, A.data() + i, j - i + 1, true, j + 1);
          if (!better(t_[ka], -1, na_t, -1)) continue;
          std::vector<int> na = A;
          std::reverse(na.begin() + i, na.begin() + j + 1);
          take(a, std::move(na), a, {});
          ++made;
        }
    }
    return made;
  }

  // Sorted from the longest: is `a` lexicographically smaller than `b`?
  bool smaller(const std::vector<long>& a, const std::vector<long>& b) const {
    std::vector<long> x, y;
    for (int i : agents_) {
      x.push_back(a[static_cast<std::size_t>(i)]);
      y.push_back(b[static_cast<std::size_t>(i)]);
    }
    std::sort(x.rbegin(), x.rend());
    std::sort(y.rbegin(), y.rend());
    return x < y;
  }
  // One random segment of the longest route (ties: the lower id) moved next to a random near cell.
  void kick(Rng& rng) {
    int a = agents_.front();
    for (int i : agents_)
      if (t_[static_cast<std::size_t>(i)] > t_[static_cast<std::size_t>(a)]) a = i;
    auto& A = r_[static_cast<std::size_t>(a)];
    const int len = 1 + static_cast<int>(rng.next() % 3);
    if (static_cast<int>(A.size()) - 1 < len) return;
    const int i = 1 + static_cast<int>(rng.next() % static_cast<std::uint64_t>(static_cast<int>(A.size()) - len));
    const std::vector<int> seg(A.begin() + i, A.begin() + i + len);
    A.erase(A.begin() + i, A.begin() + i + len);
    index();
    std::vector<Place> places;
    near(seg.front(), places);
    Place to{a, static_cast<int>(A.size())};
    if (!places.empty()) to = places[static_cast<std::size_t>(rng.next() % places.size())];
    auto& B = r_[static_cast<std::size_t>(to.agent)];
    const int at = std::clamp(to.pos + static_cast<int>(rng.next() % 2), 1, static_cast<int>(B.size()));
    B.insert(B.begin() + at, seg.begin(), seg.end());
    refresh(a);
    refresh(to.agent);
  }

  const Grid& g_;
  const StepCosts& c_;
  std::vector<std::vector<int>>& r_;
  std::vector<long>& t_;
  std::vector<int> agents_;
  std::vector<long> start_ticks_;
  std::vector<Prefix> f_;
  std::vector<std::vector<Place>> where_;
};

// Moves the search may make: enough for any plan seen (a few hundred on the paper's area).
int move_budget(const Grid& g) { return 50 * g.cells() + 1000; }
// Kicks of the iterated search: 40 on small maps, fewer on large ones (each kick's search is
// about as long as the map).
int kick_budget(const Grid& g) { return std::clamp(2000 / std::max(1, g.cells()), 0, 30); }

std::vector<char> alive_or_all(const std::vector<Vec2>& starts, const std::vector<char>& alive) {
  return alive.empty() ? std::vector<char>(starts.size(), 1) : alive;
}

}  // namespace

RoutePlan plan_routes(const Grid& g, const StepCosts& c, const std::vector<Vec2>& starts, const std::vector<char>& alive_in) {
  const std::vector<char> alive = alive_or_all(starts, alive_in);
  const int n = static_cast<int>(starts.size());
  RoutePlan plan;
  plan.routes.assign(static_cast<std::size_t>(n), {});
  plan.ticks.assign(static_cast<std::size_t>(n), 0);
  const Division d = divide_area(g, starts, alive);
  std::vector<char> is_start(static_cast<std::size_t>(g.cells()), 0);
  std::vector<int> agents;
  for (int a = 0; a < n; ++a)
    if (alive[static_cast<std::size_t>(a)]) {
      agents.push_back(a);
      is_start[static_cast<std::size_t>(g.index(g.nearest(starts[static_cast<std::size_t>(a)])))] = 1;
    }
  for (int a : agents) {
    const Cell first = g.nearest(starts[static_cast<std::size_t>(a)]);
    std::vector<int> region;
    for (int cell = 0; cell < g.cells(); ++cell)
      if (d.owner[static_cast<std::size_t>(cell)] == a && !is_start[static_cast<std::size_t>(cell)]) region.push_back(cell);
    auto& r = plan.routes[static_cast<std::size_t>(a)];
    r.push_back(g.index(first));
    for (const Cell& x : boustrophedon(g, region, first)) r.push_back(g.index(x));
  }
  Search(g, c, starts, plan.routes, plan.ticks, agents).iterate(kick_budget(g), move_budget(g));
  return plan;
}

RoutePlan replan_routes(const Grid& g, const StepCosts& c, const RoutePlan& base, const std::vector<Vec2>& starts,
                        const std::vector<char>& alive) {
  RoutePlan plan = base;
  std::vector<int> agents, lost_cells;
  std::vector<char> on_living(static_cast<std::size_t>(g.cells()), 0);
  for (std::size_t a = 0; a < base.routes.size(); ++a)
    if (!base.routes[a].empty() && alive[a]) {
      agents.push_back(static_cast<int>(a));
      for (int cell : base.routes[a]) on_living[static_cast<std::size_t>(cell)] = 1;
    }
  if (agents.empty()) throw std::invalid_argument("replan_routes: no agent with a route is alive");
  for (std::size_t a = 0; a < base.routes.size(); ++a) {
    if (alive[a]) continue;
    for (int cell : base.routes[a])
      if (!on_living[static_cast<std::size_t>(cell)]) {
        lost_cells.push_back(cell);
        on_living[static_cast<std::size_t>(cell)] = 1;
      }
    plan.routes[a].clear();
    plan.ticks[a] = 0;
  }
  // Each lost cell where it makes the longer of the route it joins the shortest (ties: the
  // lower agent, then the earlier place).
  for (int cell : lost_cells) {
    long best = std::numeric_limits<long>::max();
    int best_a = -1, best_at = -1;
    for (int a : agents) {
      const auto& r = plan.routes[static_cast<std::size_t>(a)];
      for (int at = 1; at <= static_cast<int>(r.size()); ++at) {
        std::vector<int> nr(r.begin(), r.begin() + at);
        nr.push_back(cell);
        nr.insert(nr.end(), r.begin() + at, r.end());
        const long t = route_ticks(g, c, starts[static_cast<std::size_t>(a)], nr);
        if (t < best) {
          best = t;
          best_a = a;
          best_at = at;
        }
      }
    }
    auto& r = plan.routes[static_cast<std::size_t>(best_a)];
    r.insert(r.begin() + best_at, cell);
  }
  Search(g, c, starts, plan.routes, plan.ticks, agents).iterate(kick_budget(g), move_budget(g));
  return plan;
}

namespace {
// Every agent of one process computes the same plan from the same inputs (in-process, all N
// of them): the last one is kept, per thread, and handed out again. A pure function's memo.
struct PlanMemo {
  double width = -1, height = -1;
  int rows = -1, cols = -1;
  MotionConfig motion;
  std::vector<Vec2> starts;
  std::vector<char> alive;
  std::vector<std::vector<int>> base;  // replan_routes' input
  RoutePlan result;
  bool same(const Grid& g, const MotionConfig& m) const {
    return width == g.width() && height == g.height() && rows == g.rows() && cols == g.cols() && m.dt == motion.dt &&
           m.v_max == motion.v_max && m.c1_gamma == motion.c1_gamma && m.c2_gamma == motion.c2_gamma &&
           m.epsilon == motion.epsilon && m.speed_limit == motion.speed_limit;
  }
  void set(const Grid& g, const MotionConfig& m) {
    width = g.width();
    height = g.height();
    rows = g.rows();
    cols = g.cols();
    motion = m;
  }
};
}  // namespace

void RoutePolicy::reset_team(const std::vector<Vec2>& starts, const std::vector<char>& alive) {
  thread_local PlanMemo memo;
  starts_ = starts;
  alive_start_ = alive.empty() ? std::vector<char>(starts.size(), 1) : alive;
  const MotionConfig& m = costs_.motion();
  if (!(memo.same(*grid_, m) && memo.starts == starts && memo.alive == alive_start_)) {
    memo.result = plan_routes(*grid_, costs_, starts, alive_start_);
    memo.set(*grid_, m);
    memo.starts = starts;
    memo.alive = alive_start_;
  }
  base_ = current_ = memo.result;
  alive_now_ = alive_start_;
  route_ = current_.routes[static_cast<std::size_t>(agent_)];
  cursor_ = 0;
  replans_ = 0;
}

int RoutePolicy::select(const DecisionContext& ctx) { return pick_tied(ctx.restricted, TieBreak::LowestAction); }

Decision RoutePolicy::plan(const DecisionContext& ctx, const DecisionRequest& req) {
  const Grid& g = *grid_;
  if (base_.routes.empty()) throw std::logic_error("RoutePolicy: asked to decide before reset_team()");
  if (req.alive != nullptr && *req.alive != alive_now_) {
    alive_now_ = *req.alive;
    for (std::size_t a = 0; a < alive_now_.size(); ++a) alive_now_[a] = alive_now_[a] && alive_start_[a];
    thread_local PlanMemo memo;
    if (!(memo.same(g, costs_.motion()) && memo.starts == starts_ && memo.alive == alive_now_ && memo.base == base_.routes)) {
      memo.result = replan_routes(g, costs_, base_, starts_, alive_now_);
      memo.set(g, costs_.motion());
      memo.starts = starts_;
      memo.alive = alive_now_;
      memo.base = base_.routes;
    }
    current_ = memo.result;
    ++replans_;
    // Its share of the re-plan, from where it is: the cells it does not know covered, in the
    // plan's order, then the search on that one route.
    std::vector<std::vector<int>> mine(current_.routes.size());
    std::vector<long> ticks(current_.routes.size(), 0);
    std::vector<Vec2> from(current_.routes.size(), g.centre(ctx.current));
    auto& r = mine[static_cast<std::size_t>(agent_)];
    r.push_back(g.index(ctx.current));
    for (int cell : current_.routes[static_cast<std::size_t>(agent_)])
      if (!ctx.map->test(cell) && cell != r.front()) r.push_back(cell);
    Search(g, costs_, from, mine, ticks, {agent_}).run(move_budget(g));
    route_ = std::move(r);
    cursor_ = 0;
  }
  while (cursor_ < route_.size() && ctx.map->test(route_[cursor_])) ++cursor_;
  return planned_step(g, ctx, req, cursor_ < route_.size() ? g.cell(route_[cursor_]) : kNoCell);
}

}  // namespace uavcov
