#include <catch2/catch.hpp>
#include <map>

#include "uavcov/qtable.h"
#include "uavcov/rng.h"

using namespace uavcov;

TEST_CASE("state keys hold the fused map and every agent's current point", "[qtable]") {
  const Grid g(50, 50, 4.5);
  StateKeyBuilder b(g, 3);
  REQUIRE(b.words() == 2);  // 64 map bits + 3 x 16-bit slots
  CellSet map(g.cells());
  map.set(5);
  CellSet other(g.cells());
  const NeighbourView nb{2, Cell{1, 1}, Cell{1, 2}, &other};
  DecisionContext c;
  c.agent = 0;
  c.current = Cell{0, 3};
  c.map = &map;
  c.neighbours = &nb;
  c.neighbour_count = 1;
  std::uint64_t k[2];
  b.build(c, k);
  CHECK(k[0] == (std::uint64_t{1} << 5));
  // Slot 0: own point index 3 + 1; slot 1: agent 1 out of range (0); slot 2: 9 + 1.
  CHECK(k[1] == (4ULL | (0ULL << 16) | (10ULL << 32)));
}

TEST_CASE("QTable finds what it inserted across growth, like a map", "[qtable]") {
  QTable t(3);
  std::map<std::vector<std::uint64_t>, std::int32_t> ref;
  Rng r(5);
  for (int i = 0; i < 20000; ++i) {
    std::vector<std::uint64_t> k{r.next() % 5000, r.next() % 3, 7};
    const std::int32_t id = t.insert(k.data());
    auto it = ref.find(k);
    if (it == ref.end()) {
      REQUIRE(id == static_cast<std::int32_t>(ref.size()));
      ref[k] = id;
    } else {
      REQUIRE(id == it->second);
    }
  }
  CHECK(t.size() == ref.size());
  for (const auto& [k, id] : ref) REQUIRE(t.find(k.data()) == id);
  std::uint64_t absent[3] = {999999, 0, 7};
  CHECK(t.find(absent) == -1);
  CHECK(t.memory_bytes() >= t.size() * sizeof(QRow));
  CHECK(max_q(t.row(0), ActionSet()) == 0.0);
}
