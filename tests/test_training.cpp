#include <catch2/catch.hpp>
#include <fstream>
#include <set>
#include <unistd.h>

#include "helpers.h"
#include "uavcov/eval.h"
#include "uavcov/report.h"
#include "uavcov/training.h"

using namespace uavcov;
using Catch::Matchers::Contains;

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

TEST_CASE("after a time-out the learners get R = 0: MI-Q learns nothing, MC-Q's terminal tuple is 0", "[training][timeout]") {
  const Scenario s = test::with(fixed_start(), {"episode.timeout_factor=0.3", "training.stop_unchanged=0"});
  {
    Engine e(s, Algorithm::Miq);
    Team team(e, Algorithm::Miq, s.seed);
    TrainOptions o;
    o.max_episodes = 5;
    o.stop_unchanged = 0;
    const TrainResult r = train(e, team, s.agents.initial_positions, o);
    CHECK_FALSE(r.final_episode.covered);
    for (int i = 0; i < 3; ++i) {
      const QTable& t = team.learner(i).table();
      REQUIRE(t.size() > 0);
      for (std::int32_t k = 0; k < static_cast<std::int32_t>(t.size()); ++k)
        for (int a = 1; a <= 9; ++a) REQUIRE(t.row(k).at(a) == 0.0);  // max(Q, R) with R = 0
    }
  }
  {
    Engine e(s, Algorithm::Mcq);
    Team team(e, Algorithm::Mcq, s.seed);
    team.set_training(true);
    const EpisodeResult r = e.run(s.agents.initial_positions);  // one learning episode
    REQUIRE_FALSE(r.covered);
    for (int i = 0; i < 3; ++i) {
      auto& l = static_cast<McqLearner&>(team.learner(i));
      REQUIRE_FALSE(l.memory().empty());
      // α = 1: ξ = r + γ·0 = R(T) = 0 for the terminal tuple, and its neighbours' ξ as well.
      const auto& t = l.memory().back();
      CHECK(t.next == kTerminal);
      CHECK(l.table().row(t.s).at(t.a) == 0.0);
    }
  }
}

namespace {
std::string checkpoint_error(const std::string& dir, const Scenario& s, Algorithm a) {
  try {
    read_checkpoint(dir, a, s);
  } catch (const QTableFileError& e) {
    return e.what();
  }
  return "";
}
void write_text(const std::string& path, const std::string& text) {
  FILE* f = std::fopen(path.c_str(), "w");
  std::fputs(text.c_str(), f);
  std::fclose(f);
}
}  // namespace

TEST_CASE("training.json is checked: format, scenario, agents, and a history an episode can have", "[training][persist][bad-input]") {
  const Scenario s = test::with(fixed_start(), {"training.stop_unchanged=0"});
  const std::string dir = "/tmp/uavcov-ckjson-" + std::to_string(::getpid());
  std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
  const std::string path = dir + "/training.json";
  commit_checkpoint(dir, Algorithm::Miq, s, {182.0, 175.5});
  CHECK(read_checkpoint(dir, Algorithm::Miq, s).history == std::vector<double>{182.0, 175.5});
  const std::string hash = hex64(scenario_hash(s));
  auto with_history = [&](const std::string& h, const std::string& episodes) {
    write_text(path, R"({"format":"uavcov-checkpoint-2","algo":"miq","scenario_hash":")" + hash +
                         R"(","agents":3,"episodes":)" + episodes + R"(,"history":)" + h + "}");
  };
  with_history("[182.0,-1e308]", "2");
  CHECK(checkpoint_error(dir, s, Algorithm::Miq) ==
        path + ": corrupt checkpoint: field 'history[1]' = -1e+308 is no episode time of this scenario (whole ticks of "
               "0.500000 s up to the time-out)");
  with_history("[182.25]", "1");  // not a whole tick
  CHECK_THAT(checkpoint_error(dir, s, Algorithm::Miq), Contains("field 'history[0]' = 182.25 is no episode time"));
  with_history("[182.0]", "2");
  CHECK(checkpoint_error(dir, s, Algorithm::Miq) ==
        path + ": corrupt checkpoint: field 'episodes' is not the length of the history (1)");
  with_history("[\"x\"]", "1");
  CHECK(checkpoint_error(dir, s, Algorithm::Miq) == path + ": corrupt checkpoint: field 'history[0]' is not a number");
  write_text(path, "{\"format\": ");
  CHECK_THAT(checkpoint_error(dir, s, Algorithm::Miq), Contains(path + ": corrupt checkpoint: not JSON"));
  write_text(path, "[]");
  CHECK(checkpoint_error(dir, s, Algorithm::Miq) == path + ": corrupt checkpoint: field '(top)' is not an object");
  commit_checkpoint(dir, Algorithm::Mcq, s, {182.0});
  CHECK(checkpoint_error(dir, s, Algorithm::Miq) == path + ": checkpoint is for algorithm mcq, expected miq");
  CHECK_THAT(checkpoint_error(dir, test::with(s, {"comm.radius=20"}), Algorithm::Mcq),
             Contains(path + ": checkpoint is for another scenario"));
  std::system(("rm -rf " + path + " && mkdir " + path).c_str());
  CHECK(checkpoint_error(dir, s, Algorithm::Mcq) ==
        path + ": cannot read checkpoint file: it is a directory (no checkpoint here)");
  std::system(("rm -rf " + dir).c_str());
}

TEST_CASE("a checkpoint save that fails half-way leaves the previous checkpoint whole", "[training][persist]") {
  const Scenario s = test::with(fixed_start(), {"training.stop_unchanged=0"});
  const std::string dir = "/tmp/uavcov-ckfail-" + std::to_string(::getpid());
  std::system(("rm -rf " + dir).c_str());
  Engine e(s, Algorithm::Miq);
  Team team(e, Algorithm::Miq, s.seed);
  TrainOptions o;
  o.stop_unchanged = 0;
  o.max_episodes = 20;
  const TrainResult first = train(e, team, s.agents.initial_positions, o);
  save_checkpoint(dir, team, s, first.history);
  std::vector<QTable> at20;
  for (int i = 0; i < 3; ++i) at20.push_back(team.learner(i).table());
  o.max_episodes = 40;
  const TrainResult more = train(e, team, s.agents.initial_positions, o, first.history);
  // The disk "fills" at agent 1's table: its file cannot be written.
  std::system(("mkdir -p " + agent_table_file(dir, 1, 40)).c_str());
  CHECK_THROWS_AS(save_checkpoint(dir, team, s, more.history), QTableFileError);
  Engine e2(s, Algorithm::Miq);
  Team back(e2, Algorithm::Miq, s.seed);
  CHECK(load_checkpoint(dir, back, s) == first.history);
  for (int i = 0; i < 3; ++i) CHECK(back.learner(i).table() == at20[static_cast<std::size_t>(i)]);
  // Once the disk has room again the next save commits, and the older generation goes.
  std::system(("rm -rf " + agent_table_file(dir, 1, 40)).c_str());
  save_checkpoint(dir, team, s, more.history);
  CHECK(load_checkpoint(dir, back, s) == more.history);
  CHECK_FALSE(std::ifstream(agent_table_file(dir, 0, 20)).good());
  std::system(("rm -rf " + dir).c_str());
}

namespace {
// A training with its untrained episode as the keep-best floor, as `train` runs it.
struct KeptRun {
  EpisodeResult untrained;
  TrainResult r;
};
KeptRun train_from(const Scenario& s, Algorithm a, int episodes) {
  Engine e(s, a);
  const auto starts = initial_positions(s, s.seed, 0);
  KeptRun k;
  k.untrained = e.run(starts);
  Team team(e, a, s.seed);
  TrainOptions o;
  o.max_episodes = episodes;
  o.stop_unchanged = s.training.stop_unchanged;
  o.untrained = &k.untrained;
  k.r = train(e, team, starts, o);
  return k;
}
}  // namespace

TEST_CASE("training.keep_best probes the greedy policy at new bests and keeps the shortest, never learning otherwise", "[training][keep-best]") {
  // MC-Q from a start where its final tables fly 183.0 s but the tables after episode 2's new
  // best fly 163.5 s; MI-Q on the held-out area, where no explored episode beats the untrained
  // one and the kept policy is the first probe's (nearly empty tables: 173.5 s).
  struct Case {
    std::string file;
    std::vector<std::string> sets;
    Algorithm algo;
    int episodes;
    Kept kept;
  };
  const std::vector<Case> cases = {
      {test::paper_file(50), {"agents.initial_positions=[[14.17,39.17],[49.66,44.1],[16.3,48.29]]"}, Algorithm::Mcq, 8000, Kept::Best},
      {test::source_dir() + "/scenarios/heldout/area-80x50.yaml", {}, Algorithm::Miq, 100, Kept::Best},
      {test::source_dir() + "/scenarios/paper/fixed-start.yaml", {}, Algorithm::Miq, 60, Kept::Final},
  };
  for (const Case& c : cases) {
    INFO(c.file << " " << algorithm_name(c.algo));
    const Scenario off = load_scenario(c.file, c.sets);
    std::vector<std::string> sets = c.sets;
    sets.push_back("training.keep_best=true");
    const Scenario on = load_scenario(c.file, sets);
    const KeptRun a = train_from(off, c.algo, c.episodes), b = train_from(on, c.algo, c.episodes);
    // Off: no probes, the final greedy test is the result.
    CHECK_FALSE(a.r.keep_best);
    CHECK(a.r.probes.empty());
    CHECK(a.r.trained().hash == a.r.final_episode.hash);
    // On: the probes test, they never learn: the same history and final greedy test.
    CHECK(b.r.keep_best);
    CHECK(b.r.history == a.r.history);
    CHECK(b.r.final_episode.T == a.r.final_episode.T);
    REQUIRE_FALSE(b.r.probes.empty());
    CHECK(b.r.probes.front().after == 1);
    double best_probe = b.r.probes.front().T;
    for (std::size_t k = 1; k < b.r.probes.size(); ++k) {
      CHECK(b.r.probes[k].after > b.r.probes[k - 1].after);
      // A probe follows a learning episode that set a new best.
      const auto& h = b.r.history;
      const auto at = static_cast<std::size_t>(b.r.probes[k].after);
      CHECK(h[at - 1] < *std::min_element(h.begin(), h.begin() + static_cast<std::ptrdiff_t>(at - 1)));
      best_probe = std::min(best_probe, b.r.probes[k].T);
    }
    // The best snapshot flies its probe's T again; the shortest of the three is kept.
    CHECK(b.r.best_episode.T == best_probe);
    CHECK(b.r.kept == c.kept);
    CHECK(b.r.trained().T == std::min({b.r.final_episode.T, b.r.best_episode.T, b.untrained.T}));
    CHECK(b.r.trained().T <= b.untrained.T);
    if (c.kept == Kept::Best) {
      CHECK(b.r.trained().T < b.r.final_episode.T);
      CHECK(b.r.trained().hash == b.r.best_episode.hash);
    }
    // The report says what was kept and both tests.
    const nlohmann::json j = train_json(b.r, b.untrained.T, Grid(on.area.width, on.area.height, on.sensing_radius));
    CHECK(j["T_final"].get<double>() == b.r.trained().T);
    CHECK(j["keep_best"]["kept"] == kept_name(c.kept));
    CHECK(j["keep_best"]["T_greedy_final"].get<double>() == b.r.final_episode.T);
    CHECK(j["keep_best"]["T_greedy_best"].get<double>() == b.r.best_episode.T);
    CHECK_FALSE(train_json(a.r, a.untrained.T, Grid(off.area.width, off.area.height, off.sensing_radius)).contains("keep_best"));
  }
}

TEST_CASE("a greedy-best episode flies the snapshot, and the next start puts the learner's own table back", "[training][keep-best]") {
  Scenario s = load_scenario(test::paper_file(50), {"agents.initial_positions=[[14.17,39.17],[49.66,44.1],[16.3,48.29]]",
                                                    "training.keep_best=true"});
  Engine e(s, Algorithm::Mcq);
  const auto starts = s.agents.initial_positions;
  Team team(e, Algorithm::Mcq, s.seed);
  // Without a snapshot, greedy-best is the greedy policy of the current tables.
  EpisodeOptions o;
  o.mode = EpisodeMode::GreedyBest;
  CHECK_FALSE(e.agent(0).has_best());
  const EpisodeResult none = e.run(starts, o);
  o.mode = EpisodeMode::Greedy;
  CHECK(e.run(starts, o).hash == none.hash);
  CHECK(e.agent(0).has_best());  // that greedy episode was the first probe
  const double probe_T = e.agent(0).best_T();
  o.mode = EpisodeMode::Learning;
  for (int k = 0; k < 30; ++k) e.run(starts, o);
  std::vector<std::uint64_t> own;
  for (int i = 0; i < team.size(); ++i) own.push_back(table_checksum(team.learner(i).table()));
  o.mode = EpisodeMode::GreedyBest;
  const EpisodeResult best = e.run(starts, o);
  CHECK(best.T == probe_T);
  CHECK(table_checksum(team.learner(0).table()) != own[0]);  // the snapshot flies
  o.mode = EpisodeMode::Untrained;
  e.run(starts, o);
  for (int i = 0; i < team.size(); ++i) CHECK(table_checksum(team.learner(i).table()) == own[static_cast<std::size_t>(i)]);
  // A fresh learner (a restart) has no snapshot.
  team.restart(1);
  CHECK_FALSE(e.agent(1).has_best());
}
