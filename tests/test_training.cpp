#include <catch2/catch.hpp>
#include <set>
#include <unistd.h>

#include "helpers.h"
#include "uavcov/eval.h"
#include "uavcov/training.h"

using namespace uavcov;

namespace {
Scenario fixed_start() { return load_scenario(test::source_dir() + "/scenarios/paper/fixed-start.yaml", {}); }

TrainResult run_training(const Scenario& s, Algorithm a, int episodes) {
  Engine e(s, a);
  const auto starts = initial_positions(s, s.seed, 0);
  Team team(e, a, s.seed);
  TrainOptions o;
  o.max_episodes = episodes;
  o.stop_unchanged = s.training.stop_unchanged;
  return train(e, team, starts, o);
}
}  // namespace

TEST_CASE("a short MI-Q training improves T and is deterministic", "[training][miq]") {
  const Scenario s = fixed_start();
  Engine e(s, Algorithm::Miq);
  const double untrained = e.run(s.agents.initial_positions).T;
  const TrainResult a = run_training(s, Algorithm::Miq, 400);
  const TrainResult b = run_training(s, Algorithm::Miq, 400);
  CHECK(a.history == b.history);
  CHECK(a.final_episode.hash == b.final_episode.hash);
  CHECK(a.episodes == 400);
  CHECK(a.final_episode.covered);
  CHECK(a.final_episode.T < untrained);
  CHECK(a.final_episode.T <= a.history.front());
  CHECK(a.T_best <= a.final_episode.T);
  // Exploration makes early episodes differ.
  CHECK(std::set<double>(a.history.begin(), a.history.end()).size() > 10);
}

TEST_CASE("MC-Q training converges deterministically and improves T", "[training][mcq]") {
  const Scenario s = fixed_start();
  Engine e(s, Algorithm::Mcq);
  const double untrained = e.run(s.agents.initial_positions).T;
  const TrainResult a = run_training(s, Algorithm::Mcq, 8000);
  const TrainResult b = run_training(s, Algorithm::Mcq, 8000);
  CHECK(a.history == b.history);
  CHECK(a.converged);
  CHECK(a.episodes < 8000);
  // Converged: the last 10 episodes have one T, which the greedy test reproduces.
  for (int k = 1; k <= 10; ++k) CHECK(a.history[a.history.size() - static_cast<std::size_t>(k)] == a.history.back());
  CHECK(a.final_episode.T == a.history.back());
  CHECK(a.final_episode.T < untrained);
  // The first training episode is the untrained one (all-zero tables, no exploration).
  CHECK(a.history.front() == untrained);
}

TEST_CASE("a checkpoint and --resume continue a training exactly", "[training][persist]") {
  for (Algorithm algo : {Algorithm::Miq, Algorithm::Mcq}) {
    const Scenario s = test::with(fixed_start(), {"training.stop_unchanged=0"});
    const auto starts = s.agents.initial_positions;
    const std::string dir = "/tmp/uavcov-resume-" + std::to_string(::getpid()) + algorithm_name(algo);
    std::system(("rm -rf " + dir).c_str());
    TrainOptions o;
    o.stop_unchanged = 0;

    Engine straight(s, algo);
    Team ts(straight, algo, s.seed);
    o.max_episodes = 120;
    const TrainResult all = train(straight, ts, starts, o);

    Engine first(s, algo);
    Team t1(first, algo, s.seed);
    o.max_episodes = 50;
    const TrainResult part = train(first, t1, starts, o);
    save_checkpoint(dir, t1, s, part.history);

    Engine second(s, algo);
    Team t2(second, algo, s.seed);
    const std::vector<double> history = load_checkpoint(dir, t2, s);
    CHECK(history == part.history);
    o.max_episodes = 120;
    const TrainResult rest = train(second, t2, starts, o, history);
    CHECK(rest.history == all.history);
    CHECK(rest.final_episode.hash == all.final_episode.hash);
    for (int i = 0; i < s.agents.count; ++i) CHECK(t2.learner(i).table() == ts.learner(i).table());

    // A checkpoint of another scenario or algorithm is refused.
    Engine other(test::with(s, {"comm.radius=20"}), algo);
    Team t3(other, algo, s.seed);
    CHECK_THROWS_AS(load_checkpoint(dir, t3, other.scenario()), QTableFileError);
    std::system(("rm -rf " + dir).c_str());
  }
}
