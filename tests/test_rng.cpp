#include <catch2/catch.hpp>
#include <set>

#include "uavcov/rng.h"

using namespace uavcov;

TEST_CASE("splitmix64 matches its reference values", "[rng]") {
  // Reference outputs of the published splitmix64 for state 0 (first two draws).
  CHECK(splitmix64(0) == 0xE220A8397B1DCDAFULL);
  CHECK(splitmix64(0x9E3779B97F4A7C15ULL) == 0x6E789E6AA1B965F4ULL);
}

TEST_CASE("Rng is deterministic, uniform() lies in 0 to 1 (1 excluded), below() is in range", "[rng]") {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    const auto x = a.next();
    CHECK(x == b.next());
    differs = differs || x != c.next();
  }
  CHECK(differs);
  Rng r(7);
  double sum = 0;
  for (int i = 0; i < 100000; ++i) {
    const double u = r.uniform();
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
    sum += u;
  }
  CHECK(sum / 100000 == Approx(0.5).margin(0.01));
  std::set<std::uint32_t> seen;
  for (int i = 0; i < 2000; ++i) {
    const auto k = r.below(9);
    REQUIRE(k < 9);
    seen.insert(k);
  }
  CHECK(seen.size() == 9);
}

TEST_CASE("derived seeds differ by stream and index", "[rng]") {
  std::set<std::uint64_t> s;
  for (std::uint64_t i = 0; i < 100; ++i) {
    s.insert(derive_seed(1, stream::kAgent, i));
    s.insert(derive_seed(1, stream::kInitialPositions, i));
    s.insert(derive_seed(2, stream::kAgent, i));
  }
  CHECK(s.size() == 300);
  CHECK(derive_seed(5, stream::kAgent, 3) == derive_seed(5, stream::kAgent, 3));
}
