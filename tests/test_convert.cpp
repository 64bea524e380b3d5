// Malformed DDS samples are refused with a message naming the sample, the sender and the
// field, never turned into state.
#include <catch2/catch.hpp>

#include <cmath>

#include "helpers.h"
#include "uavcov/dds/convert.h"

using namespace uavcov;
using Catch::Matchers::Contains;

namespace {
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const uavcov::dds::DdsError& e) {
    return e.what();
  }
  return "";
}

msg::GammaDecision decision(int action, int row, int col, std::size_t words) {
  msg::GammaDecision m;
  m.header(uavcov::dds::stamp(7, 0, 3, 2));
  m.action(static_cast<std::uint8_t>(action));
  msg::GammaCell c;
  c.row(static_cast<std::int16_t>(row));
  c.col(static_cast<std::int16_t>(col));
  m.target(c);
  m.decision_case(msg::CASE_RESTRICTED);
  m.gamma_map(std::vector<std::uint64_t>(words, 0));
  return m;
}
}  // namespace

TEST_CASE("a γ decision round-trips and a malformed one is refused", "[convert][bad-input]") {
  const Grid g(50, 50, 4.5);
  CellSet map(g.cells());
  map.set(5);
  Decision d;
  d.action = 9;
  d.target = Cell{4, 4};
  d.kase = DecisionCase::Nearest;
  msg::GammaDecision m;
  m.header(uavcov::dds::stamp(7, 0, 3, 2));
  uavcov::dds::decision_msg(d, map, 0, m);
  CellSet back(g.cells());
  const Decision e = uavcov::dds::decision_of(m, g, back);
  CHECK(e.action == 9);
  CHECK(e.target == Cell{4, 4});
  CHECK(e.kase == DecisionCase::Nearest);
  CHECK(back == map);

  CHECK(error_of([&] { uavcov::dds::decision_of(decision(0, 1, 1, 1), g, back); }) == "γ decision of agent 2: action 0");
  CHECK(error_of([&] { uavcov::dds::decision_of(decision(2, 9, 0, 1), g, back); }) ==
        "γ decision of agent 2: cell (9, 0) outside the 8 x 8 map");
  CHECK(error_of([&] { uavcov::dds::decision_of(decision(2, 1, 1, 3), g, back); }) ==
        "γ decision of agent 2: γ-map of 3 words, expected 1");
  const Grid small(40, 40, 4.5);  // 7 x 7 = 49 cells in one word
  CellSet sm(small.cells());
  auto bad = decision(2, 1, 1, 1);
  bad.gamma_map({std::uint64_t{1} << 60});
  CHECK(error_of([&] { uavcov::dds::decision_of(bad, small, sm); }) == "γ decision of agent 2: γ-map has bits beyond its 49 cells");
}

TEST_CASE("a malformed decision request or report is refused", "[convert][bad-input]") {
  const Grid g(50, 50, 4.5);
  std::vector<NeighbourView> views;
  std::vector<CellSet> maps;
  std::vector<char> alive;
  msg::DecisionRequest r;
  r.header(uavcov::dds::stamp(7, 0, 3, -1));
  r.agent(0);
  r.x(10);
  r.y(10);
  r.reason(static_cast<msg::RequestReason>(5));  // a hostile peer can send any number
  CHECK(error_of([&] { uavcov::dds::request_of(r, g, 3, 0, views, maps, alive); }) == "decision request: reason 5");
  r.reason(msg::REASON_REACHED);
  CHECK(error_of([&] { uavcov::dds::request_of(r, g, 3, 0, views, maps, alive); }).empty());
  CHECK(error_of([&] { uavcov::dds::request_of(r, g, 3, 1, views, maps, alive); }) == "decision request: addressed to agent 0");
  msg::NeighbourInfo n;
  n.id(7);
  r.neighbours({n});
  CHECK(error_of([&] { uavcov::dds::request_of(r, g, 3, 0, views, maps, alive); }) == "decision request: neighbour id 7");
  n.id(0);  // itself
  r.neighbours({n});
  CHECK(error_of([&] { uavcov::dds::request_of(r, g, 3, 0, views, maps, alive); }) == "decision request: neighbour id 0");
  r.neighbours({});
  r.x(std::nan(""));
  CHECK(error_of([&] { uavcov::dds::request_of(r, g, 3, 0, views, maps, alive); }) == "decision request: x is not a finite number");
  r.x(1e300);
  CHECK(error_of([&] { uavcov::dds::request_of(r, g, 3, 0, views, maps, alive); }) == "decision request: position far outside the area");
  r.x(10);
  r.header(uavcov::dds::stamp(7, 0, -5, -1));
  CHECK(error_of([&] { uavcov::dds::request_of(r, g, 3, 0, views, maps, alive); }) == "decision request: tick = -5 outside 0..2000000");
  r.header(uavcov::dds::stamp(7, 0, 3, -1));
  r.alive({0b101});  // agents 0 and 2 alive of 3
  CHECK(error_of([&] { uavcov::dds::request_of(r, g, 3, 0, views, maps, alive); }).empty());
  CHECK(alive == std::vector<char>{1, 0, 1});
  CHECK(error_of([&] { uavcov::dds::request_of(r, g, 3, 1, views, maps, alive); }) == "decision request: addressed to agent 0");
  r.alive({0b1101});
  CHECK(error_of([&] { uavcov::dds::request_of(r, g, 3, 0, views, maps, alive); }) ==
        "decision request: alive set names agents beyond the 3");
  r.alive({0b110});
  CHECK(error_of([&] { uavcov::dds::request_of(r, g, 3, 0, views, maps, alive); }) ==
        "decision request: the alive set does not hold its addressee");
  r.alive({1, 0});
  CHECK(error_of([&] { uavcov::dds::request_of(r, g, 3, 0, views, maps, alive); }) ==
        "decision request: alive set of 2 words, expected 1");
  r.alive({});

  CHECK(error_of([&] { uavcov::dds::neighbours_of({1, 2, 0}, 3, "episode report"); }) ==
        "episode report: final neighbours list too short");
  CHECK(error_of([&] { uavcov::dds::neighbours_of({1, 5, 0, 0}, 3, "episode report"); }) == "episode report: neighbour id 5");
  CHECK(uavcov::dds::neighbours_of({1, 2, 0, 1, 0}, 3, "x") == std::vector<std::vector<int>>{{2}, {}, {0}});

  msg::EpisodeReport rep;
  rep.T(0);
  rep.ticks(1);
  CHECK_THAT(error_of([&] {
               msg::EpisodeReport bad = rep;
               bad.T(-1e308);
               std::vector<std::vector<int>> x;
               uavcov::dds::result_of(bad, Scenario{}, g, {Vec2(1, 1), Vec2(2, 2), Vec2(3, 3)}, x);
             }),
             Contains("is not its tick count's time"));
  rep.visits({0, 1, 1, 4});
  rep.final_neighbours({0, 0, 0});
  std::vector<std::vector<int>> nb;
  const Scenario s;
  CHECK_THAT(error_of([&] { uavcov::dds::result_of(rep, s, g, {Vec2(1, 1), Vec2(2, 2), Vec2(3, 3)}, nb); }),
             Contains("episode report: visits list of 4 values"));
}
