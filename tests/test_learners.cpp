#include <catch2/catch.hpp>
#include <cmath>
#include <initializer_list>

#include "helpers.h"
#include "uavcov/learners.h"
#include "uavcov/training.h"

using namespace uavcov;
using uavcov::test::set_of;

namespace {
const Grid g(50, 50, 4.5);


// Drives a learner through hand-made decisions of agent 0 (alone unless neighbours given).
struct Feeder {
  CellSet map{g.cells()};
  std::array<int, 10> coverings{};
  std::vector<NeighbourView> nb;

  DecisionContext ctx(Cell current, DecisionReason why, int arrival) {
    DecisionContext c;
    c.agent = 0;
    c.reason = why;
    c.current = current;
    c.map = &map;
    c.neighbours = nb.data();
    c.neighbour_count = static_cast<int>(nb.size());
    c.coverings = &coverings;
    c.arrival_coverings = arrival;
    return c;
  }
  // One decision: `action` chosen in `kase` with A' = `restricted`.
  void decide(Policy& p, Cell current, int action, DecisionCase kase, ActionSet restricted, int arrival = 0,
              DecisionReason why = DecisionReason::Reached) {
    DecisionContext c = ctx(current, why, arrival);
    c.restricted = restricted;
    Decision d;
    d.action = action;
    d.kase = kase;
    d.restricted = kase == DecisionCase::Restricted ? restricted : ActionSet();
    d.target = apply_action(current, action);
    p.observe(c, d);
    p.commit();
  }
  std::vector<std::uint64_t> key(const Learner& l, Cell current) {
    std::vector<std::uint64_t> k(static_cast<std::size_t>(l.keys().words()));
    DecisionContext c = ctx(current, DecisionReason::Reached, 0);
    l.keys().build(c, k.data());
    return k;
  }
};

Scenario scenario(const std::vector<std::string>& sets) { return test::with(Scenario{}, sets); }
}  // namespace

TEST_CASE("MC-Q update (5.1) by hand, max over the restricted row A^p only", "[learners][mcq]") {
  const Scenario s = scenario({"mcq.alpha=0.5", "mcq.w=1"});
  McqLearner l(s, g, 0);
  Feeder f;
  // s0 at (3,3): action 2 (right), A' = {2, 4}.
  f.decide(l, Cell{3, 3}, 2, DecisionCase::Restricted, set_of({2, 4}));
  const auto k0 = f.key(l, Cell{3, 3});
  f.map.set(g.index(Cell{3, 3}));
  f.map.set(g.index(Cell{3, 4}));
  // Pre-set s1's row: A^p will be {8, 9}; action 1 holds a large value outside A^p.
  const auto k1 = f.key(l, Cell{3, 4});
  QRow& r1 = l.table().row(l.table().insert(k1.data()));
  r1.at(8) = 2.0;
  r1.at(9) = 5.0;
  r1.at(1) = 100.0;
  // Reach s1 on a point covered once before: arrival reward -0.2 (k_r = 1).
  f.decide(l, Cell{3, 4}, 8, DecisionCase::Restricted, set_of({8, 9}), 1);
  const QRow& r0 = l.table().row(l.table().find(k0.data()));
  // ξ = Q + α (r + γ max_{8,9} Q(s1) - Q) = 0 + 0.5 (-0.2 + 0.8 * 5 - 0) = 1.9; w = 1.
  CHECK(r0.at(2) == Approx(1.9));
  CHECK(ActionSet(r0.experienced).has(2));
  CHECK(r0.next[1] == l.table().find(k1.data()));
  CHECK(ActionSet(r0.next_allowed[1]) == set_of({8, 9}));
  CHECK(r0.allowed == set_of({2, 4}).bits());
}

TEST_CASE("MC-Q cooperative update (5.2) uses only neighbours that experienced (s, a)", "[learners][mcq]") {
  const Scenario s = scenario({"agents.count=3"});  // α = 1, γ = 0.8, w = 0.5
  McqLearner a0(s, g, 0), a1(s, g, 1), a2(s, g, 2);
  InProcessPeers peers({&a0, &a1, &a2});
  a0.set_peers(&peers);
  CellSet theirs(g.cells());
  Feeder f;
  f.nb = {NeighbourView{1, Cell{0, 0}, Cell{0, 1}, &theirs}, NeighbourView{2, Cell{7, 7}, Cell{7, 6}, &theirs}};
  const auto k0 = f.key(a0, Cell{3, 3});
  // Neighbour 1 has experienced (s0, 2): Q = 1.0, led to a row whose A^p {4} holds 2.0.
  {
    QTable& t = a1.table();
    const std::int32_t r = t.insert(k0.data());
    std::vector<std::uint64_t> other(k0);
    other[0] ^= 1;
    const std::int32_t n = t.insert(other.data());
    t.row(n).at(4) = 2.0;
    t.row(n).at(5) = 50.0;  // outside A^p
    t.row(r).at(2) = 1.0;
    t.row(r).next[1] = n;
    t.row(r).next_allowed[1] = set_of({4}).bits();
    t.row(r).experienced = set_of({2}).bits();
  }
  // Neighbour 2 has a row for s0 but never took action 2 there: it is left out.
  a2.table().row(a2.table().insert(k0.data())).at(2) = -7.0;

  f.decide(a0, Cell{3, 3}, 2, DecisionCase::Restricted, set_of({2, 8}));
  f.map.set(g.index(Cell{3, 4}));
  f.decide(a0, Cell{3, 4}, 8, DecisionCase::Restricted, set_of({8}), 1);  // r = -0.2
  // ξ_0 = 0 + 1 (-0.2 + 0.8 * 0 - 0) = -0.2; ξ_1 = 1 + 1 (-0.2 + 0.8 * 2 - 1) = 1.4.
  // Q = w ξ_0 + w ξ_1 = 0.5 (-0.2) + 0.5 (1.4) = 0.6.
  CHECK(a0.table().row(a0.table().find(k0.data())).at(2) == Approx(0.6));
  double x;
  CHECK_FALSE(a2.xi_committed(k0.data(), 2, -0.2, x));
  REQUIRE(a1.xi_committed(k0.data(), 2, -0.2, x));
  CHECK(x == Approx(1.4));
}

TEST_CASE("a case-2 state has a one-action row, and its value is what the state before sees", "[learners][mcq]") {
  const Scenario s = scenario({"mcq.w=1"});
  McqLearner l(s, g, 0);
  Feeder f;
  f.decide(l, Cell{3, 3}, 2, DecisionCase::Restricted, set_of({2, 4, 6}));
  f.map.set(g.index(Cell{3, 4}));
  const auto k1 = f.key(l, Cell{3, 4});
  // s1 is a case-2 state whose only action 6 once gave -1; its other entries stay 0 but
  // are not part of the row.
  QRow& r1 = l.table().row(l.table().insert(k1.data()));
  r1.at(6) = -1.0;
  f.decide(l, Cell{3, 4}, 6, DecisionCase::Nearest, ActionSet(), 0);
  CHECK(ActionSet(l.table().row(l.table().find(k1.data())).allowed) == set_of({6}));
  // Q(s0, 2) = w (0 + γ max_{6} Q(s1)) = 0.8 * -1 = -0.8, not 0.8 * max over all nine = 0.
  CHECK(l.table().row(0).at(2) == Approx(-0.8));
}

TEST_CASE("Algorithm 3 propagates a negative reward back to the first state with more than one action", "[learners][mcq]") {
  for (bool backprop : {true, false}) {
    // r_c = 20 < 40: back-propagation on; r_c = 50: off.
    const Scenario s = scenario({"mcq.w=1", backprop ? "comm.radius=20" : "comm.radius=50"});
    McqLearner l(s, g, 0);
    REQUIRE(l.back_propagates() == backprop);
    Feeder f;
    f.decide(l, Cell{3, 3}, 2, DecisionCase::Restricted, set_of({2, 4, 6}));  // s0: 3 actions
    f.map.set(g.index(Cell{3, 4}));
    f.decide(l, Cell{3, 4}, 2, DecisionCase::Nearest, ActionSet(), 0);  // s1: 1 action, r = 0
    f.map.set(g.index(Cell{3, 5}));
    f.decide(l, Cell{3, 5}, 2, DecisionCase::Nearest, ActionSet(), 0);  // s2: 1 action, r = 0
    f.map.set(g.index(Cell{3, 6}));
    f.decide(l, Cell{3, 6}, 8, DecisionCase::Restricted, set_of({8}), 1);  // (s2, 2) got -0.2
    const auto& m = l.memory();
    REQUIRE(m.size() == 3);
    auto q = [&](std::size_t k) { return l.table().row(m[k].s).at(m[k].a); };
    CHECK(q(2) == Approx(-0.2));
    if (backprop) {
      CHECK(q(1) == Approx(0.8 * -0.2));        // re-updated with the new Q(s2)
      CHECK(q(0) == Approx(0.8 * 0.8 * -0.2));  // s0 offered 3 actions: the chain stops here
    } else {
      CHECK(q(1) == 0.0);
      CHECK(q(0) == 0.0);
    }
  }
}

namespace {
// One decision of a tick without the tick's end: a conflict re-plan comes in the same tick.
void observe_only(Feeder& f, Policy& p, int tick, Cell current, int action, ActionSet restricted, int arrival,
                  DecisionReason why) {
  DecisionContext c = f.ctx(current, why, arrival);
  c.tick = tick;
  c.restricted = restricted;
  Decision d;
  d.action = action;
  d.kase = DecisionCase::Restricted;
  d.restricted = restricted;
  d.target = apply_action(current, action);
  p.observe(c, d);
}
}  // namespace

TEST_CASE("a conflict re-plan points the tuple completed at that reach at the re-planned state", "[learners][mcq]") {
  for (bool same_key : {true, false}) {
    const Scenario s = scenario({"mcq.w=1", "agents.count=2"});
    McqLearner l(s, g, 0);
    CellSet theirs(g.cells());
    Feeder f;
    f.nb = {NeighbourView{1, Cell{0, 0}, Cell{0, 1}, &theirs}};
    observe_only(f, l, 0, Cell{3, 3}, 2, set_of({2, 4}), 0, DecisionReason::Reached);  // s0: right
    l.commit();
    const auto k0 = f.key(l, Cell{3, 3});
    f.map.set(g.index(Cell{3, 3}));
    f.map.set(g.index(Cell{3, 4}));
    const auto k1 = f.key(l, Cell{3, 4});
    l.table().row(l.table().insert(k1.data())).at(8) = -1.0;  // s1: down once gave -1
    // Tick 5, round 0: (3,4) reached, right (3,5) chosen from A' = {2, 8}. The neighbour
    // chooses (3,5) too and keeps it: round 1 re-plans down from A' = {8}.
    observe_only(f, l, 5, Cell{3, 4}, 2, set_of({2, 8}), 0, DecisionReason::Reached);
    if (!same_key) f.map.set(g.index(Cell{0, 7}));  // the winner's map, fused at the re-plan
    const auto k1r = f.key(l, Cell{3, 4});
    f.nb[0].next = Cell{3, 5};
    observe_only(f, l, 5, Cell{3, 4}, 8, set_of({8}), 0, DecisionReason::Conflict);
    const std::int32_t r0 = l.table().find(k0.data()), r1 = l.table().find(k1.data()), r1r = l.table().find(k1r.data());
    REQUIRE(r1r >= 0);
    CHECK(l.table().row(r0).at(2) == 0.0);  // the redone update is deferred to the tick's end
    l.commit();
    // No tuple refers to the discarded decision (s1, 2): s' is the re-planned state, A^p = {8}.
    REQUIRE(l.memory().size() == 1);
    const auto& t = l.memory()[0];
    CHECK(t.next == r1r);
    CHECK(ActionSet(t.next_allowed) == set_of({8}));
    const QRow& q0 = l.table().row(r0);
    CHECK(q0.next[1] == r1r);
    CHECK(ActionSet(q0.next_allowed[1]) == set_of({8}));
    // Q(s0, 2) = w (0 + γ max_{8} Q(s1')): -0.8 on the same key; 0 on the new key (unvisited).
    CHECK(q0.at(2) == Approx(same_key ? -0.8 : 0.0));
    // The discarded A' {2, 8} is not the row's: only the re-plan's {8} is.
    CHECK(ActionSet(l.table().row(r1).allowed) == (same_key ? set_of({8}) : ActionSet()));
    CHECK(ActionSet(l.table().row(r1r).allowed) == set_of({8}));
    // The decision in flight is the re-plan's: the episode's terminal tuple is (s1', 8).
    EpisodeEnd e;
    e.R = 10;
    l.end_episode(e);
    l.commit();
    REQUIRE(l.memory().size() == 2);
    CHECK(l.memory()[1].s == r1r);
    CHECK(l.memory()[1].a == 8);
  }
}

TEST_CASE("a conflict re-plan redoes the update and Algorithm 3's chain from the values before them", "[learners][mcq]") {
  // α = 0.5: a redo on top of the first update would give another value.
  const Scenario s = scenario({"mcq.w=1", "mcq.alpha=0.5", "comm.radius=20", "agents.count=2"});
  McqLearner l(s, g, 0);
  REQUIRE(l.back_propagates());
  CellSet theirs(g.cells());
  Feeder f;
  f.nb = {NeighbourView{1, Cell{0, 0}, Cell{0, 1}, &theirs}};
  observe_only(f, l, 0, Cell{3, 3}, 2, set_of({2, 4, 6}), 0, DecisionReason::Reached);  // s0: 3 actions
  l.commit();
  f.map.set(g.index(Cell{3, 4}));
  f.decide(l, Cell{3, 4}, 2, DecisionCase::Nearest, ActionSet(), 0);  // s1: case 2, r = 0
  f.map.set(g.index(Cell{3, 5}));
  const auto k2 = f.key(l, Cell{3, 5});
  l.table().row(l.table().insert(k2.data())).at(8) = -1.0;
  // (s1, 2) reached a point covered once: r = -0.2, Algorithm 3 on. Round 0 chooses 2.
  observe_only(f, l, 9, Cell{3, 5}, 2, set_of({2, 8}), 1, DecisionReason::Reached);
  f.nb[0].next = Cell{3, 6};
  observe_only(f, l, 9, Cell{3, 5}, 8, set_of({8}), 1, DecisionReason::Conflict);
  l.commit();
  const auto& m = l.memory();
  REQUIRE(m.size() == 2);
  auto q = [&](std::size_t k) { return l.table().row(m[k].s).at(m[k].a); };
  // Q(s1, 2) = 0 + 0.5 (-0.2 + 0.8 max_{8} Q(s2) - 0) = -0.5 (on top of the first update's
  // -0.1 it would be -0.55); the chain: Q(s0, 2) = 0.5 (0 + 0.8 (-0.5)) = -0.2.
  CHECK(q(1) == Approx(-0.5));
  CHECK(q(0) == Approx(-0.2));
  CHECK(ActionSet(m[1].next_allowed) == set_of({8}));
}

TEST_CASE("MC-Q training: every tuple's s' and A^p are those of the decision carried out next", "[learners][mcq]") {
  // From the fixed start about two decisions per episode lose a conflict (docs/readings.md 12).
  for (int rc : {50, 20, 10}) {
    const Scenario s = test::with(load_scenario(test::source_dir() + "/scenarios/paper/fixed-start.yaml", {}),
                                  {"comm.radius=" + std::to_string(rc)});
    Engine e(s, Algorithm::Mcq);
    Team team(e, Algorithm::Mcq, s.seed);
    int conflicts = 0, checked = 0;
    for (int episode = 0; episode < 60; ++episode) {
      const EpisodeResult r = e.run(s.agents.initial_positions);
      conflicts += r.conflicts;
      for (int i = 0; i < team.size(); ++i) {
        const auto& m = dynamic_cast<McqLearner&>(team.learner(i)).memory();
        for (std::size_t k = 0; k + 1 < m.size(); ++k) {
          ++checked;
          CHECK(m[k].next == m[k + 1].s);
          CHECK(m[k].next_allowed == m[k + 1].allowed);
          CHECK(ActionSet(m[k].next_allowed).has(m[k + 1].a));
        }
      }
    }
    CHECK(conflicts > 20);
    CHECK(checked > 1000);
  }
}

TEST_CASE("MC-Q gives R(T) to the terminal tuple at the end of the episode", "[learners][mcq]") {
  const Scenario s = scenario({"mcq.w=1", "mcq.gamma=0.5"});
  McqLearner l(s, g, 0);
  Feeder f;
  f.decide(l, Cell{3, 3}, 2, DecisionCase::Restricted, set_of({2, 4}));
  f.map.set(g.index(Cell{3, 4}));
  f.decide(l, Cell{3, 4}, 4, DecisionCase::Restricted, set_of({4}), 0);
  EpisodeEnd e;
  e.R = 40;
  l.end_episode(e);
  l.commit();
  const auto& m = l.memory();
  REQUIRE(m.size() == 2);
  CHECK(l.table().row(m[1].s).at(4) == Approx(40.0));  // terminal: r = R(T), no next state
  CHECK(l.table().row(m[0].s).at(2) == Approx(0.0));   // r_c = 50: no back-propagation
}

TEST_CASE("MI-Q episodic update (5.10) and the row renewal rule", "[learners][miq]") {
  QRow row;
  MiqLearner::episodic_update(row, 2, 10.0);
  CHECK(row.at(2) == 10.0);
  // A newer trajectory reaching the same maximum through action 4: 2 is cleared.
  MiqLearner::episodic_update(row, 4, 10.0);
  CHECK(row.at(4) == 10.0);
  CHECK(row.at(2) == 0.0);
  // A smaller R does not lower a value: max(Q, R).
  MiqLearner::episodic_update(row, 4, 3.0);
  CHECK(row.at(4) == 10.0);
  // A new value below the row's maximum sits beside it.
  MiqLearner::episodic_update(row, 6, 5.0);
  CHECK(row.at(6) == 5.0);
  CHECK(row.at(4) == 10.0);
}

TEST_CASE("MI-Q exploration probability (5.11) decays with the training's ticks", "[learners][miq]") {
  const Scenario s;
  MiqLearner l(s, g, 0, 1);
  CHECK(l.exploration(0) == Approx(1.0));
  l.set_training_ticks(1'000'000);  // λ_d t = 3: 0.05 + 0.95 e^-3
  CHECK(l.exploration(0) == Approx(0.05 + 0.95 * std::exp(-3.0)));
  CHECK(l.exploration(100000) == Approx(0.05 + 0.95 * std::exp(-3.3)));
}

TEST_CASE("MI-Q explores only inside the prioritised subset and exploits the best entry", "[learners][miq]") {
  Feeder f;
  DecisionContext c = f.ctx(Cell{3, 3}, DecisionReason::Reached, 0);
  c.restricted = set_of({2, 3, 4, 9});  // hv {2, 4}, diagonal {3, 9}
  {
    const Scenario s = scenario({"miq.p_start=1", "miq.p_stop=1"});  // always explore
    MiqLearner l(s, g, 0, 7);
    int seen[10] = {};
    for (int i = 0; i < 400; ++i) ++seen[l.select(c)];
    CHECK(seen[2] > 100);
    CHECK(seen[4] > 100);
    CHECK(seen[2] + seen[4] == 400);
  }
  {
    const Scenario s = scenario({"miq.p_start=0", "miq.p_stop=0"});  // never explore
    MiqLearner l(s, g, 0, 7);
    const auto k = f.key(l, Cell{3, 3});
    QRow& r = l.table().row(l.table().insert(k.data()));
    r.at(4) = 30;
    r.at(3) = 60;  // higher, but diagonal: not in the subset while hv actions are left
    CHECK(l.select(c) == 4);
    c.restricted = set_of({3, 9});
    CHECK(l.select(c) == 3);
  }
}

TEST_CASE("MI-Q never credits a decision that a conflict re-plan discarded", "[learners][miq]") {
  const Scenario s = scenario({"miq.p_start=0", "miq.p_stop=0"});
  MiqLearner l(s, g, 0, 1);
  Feeder f;
  const auto k0 = f.key(l, Cell{3, 3});
  f.decide(l, Cell{3, 3}, 2, DecisionCase::Restricted, set_of({2, 4}));                  // round 0: right
  f.decide(l, Cell{3, 3}, 4, DecisionCase::Restricted, set_of({4}), 0, DecisionReason::Conflict);  // lost it: up
  REQUIRE(l.memory().size() == 1);
  CHECK(l.memory()[0].second == 4);
  f.map.set(g.index(Cell{2, 3}));
  f.decide(l, Cell{2, 3}, 2, DecisionCase::Restricted, set_of({2}), 0);
  REQUIRE(l.memory().size() == 2);
  EpisodeEnd e;
  e.R = 50;
  l.end_episode(e);
  const QRow& r0 = l.table().row(l.table().find(k0.data()));
  CHECK(r0.at(4) == 50.0);
  CHECK(r0.at(2) == 0.0);  // the discarded "right" earned nothing
}
