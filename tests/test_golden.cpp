// Known values, pinned. Every other determinism test compares a build with itself; these
// compare it with numbers written down once, so a change of behaviour fails here and must be
// acknowledged by changing the number in the same commit (with the reason in its message).
#include <catch2/catch.hpp>

#include "helpers.h"
#include "uavcov/eval.h"
#include "uavcov/report.h"
#include "uavcov/rng.h"
#include "uavcov/training.h"

using namespace uavcov;

namespace {
Scenario fixed_start() { return load_scenario(test::source_dir() + "/scenarios/paper/fixed-start.yaml", {}); }

std::string checksums(Team& t) {
  std::string s;
  for (int i = 0; i < t.size(); ++i) s += (i ? "," : "") + hex64(table_checksum(t.learner(i).table()));
  return s;
}
}  // namespace

TEST_CASE("xoshiro256** reproduces its reference outputs", "[golden][rng]") {
  // The reference implementation's outputs for the state {1, 2, 3, 4}.
  Rng r(0);
  r.set_state({1, 2, 3, 4});
  const std::uint64_t want[] = {11520ULL,
                                0ULL,
                                1509978240ULL,
                                1215971899390074240ULL,
                                1216172134540287360ULL,
                                607988272756665600ULL,
                                16172922978634559625ULL,
                                8476171486693032832ULL,
                                10595114339597558777ULL,
                                2904607092377533576ULL};
  for (std::uint64_t w : want) CHECK(r.next() == w);
  // Seeding through splitmix64 and the uniform draw, pinned as first computed.
  Rng s(42);
  CHECK(s.next() == 0x5c8961e1f2055d33ULL);
  CHECK(s.uniform() == 0x1.c305d1d0908cdp-1);  // (next() >> 11) * 2^-53, exactly
  CHECK(derive_seed(1, stream::kInitialPositions, 0) == 0x7bedbf68528780bdULL);
}

TEST_CASE("the paper scenario's episodes are pinned: T and trajectory hash", "[golden][engine]") {
  const Scenario paper = test::paper(50);
  Engine e(paper, Algorithm::Miq);
  const EpisodeResult r = e.run(initial_positions(paper, paper.seed, 0));
  CHECK(r.T == 171.0);
  CHECK(hex64(r.hash) == "474c5137377b36a5");

  const Scenario s = fixed_start();
  struct Want {
    Algorithm algo;
    double T;
    const char* hash;
  } untrained[] = {{Algorithm::Miq, 182.0, "a517b8e55e154373"}, {Algorithm::Mcq, 173.5, "f7abfc7ab96db104"}};
  for (const Want& w : untrained) {
    INFO(algorithm_name(w.algo));
    Engine u(s, w.algo);
    const EpisodeResult ru = u.run(s.agents.initial_positions);
    CHECK(ru.T == w.T);
    CHECK(hex64(ru.hash) == w.hash);
  }
}

TEST_CASE("training from the fixed start is pinned: episodes, trained T, hash, Q-tables", "[golden][training]") {
  const Scenario s = fixed_start();
  struct Want {
    Algorithm algo;
    int episodes;
    double T;
    const char* hash;
    const char* tables;
  } trained[] = {
      // MI-Q after a conflict re-plan stopped crediting the discarded decision (issue 8):
      // same T, other trajectory and tables (was 79ffad0f21990bab).
      {Algorithm::Miq, 4000, 139.5, "97bdebeadbcdf98a", "f1b62606cc38c7bd,f73f567349941dc9,4b3f0ec68dee41e5"},
      // MC-Q after the conflict re-plan fix (issue 8): 52 episodes / 165.0 s before it.
      {Algorithm::Mcq, 940, 139.0, "eac92a8d56f7ca51", "120aec213e55bce8,15e567d22c14b03e,a044f8fa18bdb202"},
  };
  for (const Want& w : trained) {
    INFO(algorithm_name(w.algo));
    Engine e(s, w.algo);
    Team team(e, w.algo, s.seed);
    TrainOptions o;
    o.max_episodes = training_episodes(s, w.algo);
    o.stop_unchanged = s.training.stop_unchanged;
    const TrainResult r = train(e, team, s.agents.initial_positions, o);
    CHECK(r.episodes == w.episodes);
    CHECK(r.final_episode.T == w.T);
    CHECK(hex64(r.final_episode.hash) == w.hash);
    CHECK(checksums(team) == w.tables);
  }
}
