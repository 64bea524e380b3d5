// Injected faults in-process (faults.h): declared in a scenario, refused when they make no
// sense, deterministic for a seed, and doing what docs/faults.md says.
#include <catch2/catch.hpp>

#include <set>

#include "helpers.h"
#include "uavcov/eval.h"
#include "uavcov/faults.h"
#include "uavcov/training.h"

using namespace uavcov;
using Catch::Matchers::Contains;

namespace {
std::string error_of(const std::string& yaml) {
  try {
    load_scenario_string(yaml, "f.yaml").validate();
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}
EpisodeResult episode(const Scenario& s, int init = 0) {
  Engine e(s, Algorithm::Miq);
  EpisodeOptions o;
  return e.run(initial_positions(s, s.seed, static_cast<std::uint64_t>(init)), o);
}
Scenario faults(const std::string& yaml) { return load_scenario_string("seed: 1\n" + yaml, "f.yaml"); }
}  // namespace

TEST_CASE("faults are declared in a scenario and refused when they make no sense", "[faults][bad-input]") {
  const Scenario s = faults(
      "faults:\n"
      "  links:\n"
      "    - {loss: 0.3}\n"
      "    - {from: 0, to: 2, delay: 2.0, start: 10, end: 60}\n"
      "  partitions:\n"
      "    - {groups: [[0], [1, 2]], start: 20, end: 80}\n"
      "  processes:\n"
      "    - {agent: 1, kill: {episode: 0, time: 40}}\n"
      "    - {agent: 1, restart: {episode: 2}}\n"
      "    - {agent: 2, stall: {episode: 0, time: 10, seconds: 3}}\n"
      "    - {role: coordinator, kill: {episode: 30}}\n");
  CHECK_NOTHROW(s.validate());
  REQUIRE(s.faults.links.size() == 2);
  CHECK(s.faults.links[1].delay == 2.0);
  CHECK(s.faults.links[1].when.end == 60);
  CHECK(s.faults.partitions[0].groups == std::vector<std::vector<int>>{{0}, {1, 2}});
  REQUIRE(s.faults.processes.size() == 4);
  CHECK(s.faults.processes[3].role == FaultRole::Coordinator);
  CHECK(s.faults.processes[2].seconds == 3);
  CHECK(error_of("faults: {links: [{lose: 0.3}]}\n") ==
        "f.yaml:1:19: key 'faults.links[0]': unknown key 'lose' (did you mean 'loss'?) (allowed: from, to, loss, delay, start, end, episode)");
  CHECK(error_of("faults: {links: [{loss: 1.5}]}\n") == "f.yaml:1:25: key 'faults.links[0].loss': must be >= 0 and <= 1");
  CHECK(error_of("faults: {links: [{from: 0, to: 7, loss: 0.1}]}\n") ==
        "f.yaml:1:17: key 'faults.links[0].to': agent 7 does not exist (agents.count = 3)");
  CHECK(error_of("faults: {links: [{loss: 0.1, start: 50, end: 20}]}\n") ==
        "f.yaml:1:46: key 'faults.links[0].end': the window ends before it starts");
  CHECK(error_of("faults: {links: [{from: 1, to: 1, delay: 1}]}\n") ==
        "f.yaml:1:17: key 'faults.links[0]': a link from agent 1 to itself");
  CHECK(error_of("faults: {partitions: [{groups: [[0, 1], [1, 2]]}]}\n") ==
        "f.yaml:1:22: key 'faults.partitions[0].groups': agent 1 is in two groups");
  CHECK(error_of("faults: {processes: [{agent: 1, restart: {episode: 2}}]}\n") ==
        "f.yaml:1:21: key 'faults.processes[0].restart': agent 1 is not killed in an episode before 2");
  CHECK(error_of("faults: {processes: [{agent: 5, kill: {episode: 0}}]}\n") ==
        "f.yaml:1:21: key 'faults.processes[0].agent': agent 5 does not exist (agents.count = 3)");
  CHECK(error_of("faults: {processes: [{role: world, stall: {episode: 0, seconds: 1}}]}\n") ==
        "f.yaml:1:22: key 'faults.processes[0]': the world and the coordinator can only be killed");
  CHECK(error_of("faults: {processes: [{agent: 1, kill: {episode: 0}, stall: {episode: 0, seconds: 1}}]}\n") ==
        "f.yaml:1:22: key 'faults.processes[0]': needs exactly one of kill, restart, stall");
  CHECK(error_of("faults: {links: {loss: 0.1}}\n") == "f.yaml:1:17: key 'faults.links': expected a list, got {loss: 0.1}");
  // issue 22: a kill at 1e300 s overflowed to tick 0 and killed the agent at the start.
  CHECK(error_of("faults: {processes: [{agent: 1, kill: {episode: 0, time: 1e300}}]}\n") ==
        "f.yaml:1:21: key 'faults.processes[0].kill.time': 1e+300 s is after the episode's time-out (393.75 s): it would "
        "never happen");
  CHECK(error_of("faults: {processes: [{agent: 2, stall: {episode: 0, time: 500, seconds: 1}}]}\n") ==
        "f.yaml:1:21: key 'faults.processes[0].stall.time': 500 s is after the episode's time-out (393.75 s): it would "
        "never happen");
  CHECK_NOTHROW(faults("faults: {processes: [{agent: 1, kill: {episode: 0, time: 393.75}}]}\n").validate());
  // --set works for a whole list.
  Scenario t;
  apply_override(t, "faults.links=[{loss: 0.2, episode: 3}]");
  CHECK(t.faults.links[0].when.episode == 3);
  CHECK(scenario_hash(t) != scenario_hash(Scenario{}));
}

TEST_CASE("the link filter is deterministic, counter-based and does what each fault says", "[faults]") {
  const Scenario plain = test::paper(50);
  const EpisodeResult base = episode(plain);
  CHECK(base.lost_exchanges + base.delayed_exchanges + base.lost_positions + base.delayed_positions == 0);
  // A fault that does nothing changes nothing.
  const EpisodeResult zero = episode(test::with(plain, {"faults.links=[{loss: 0}]"}));
  CHECK(zero.hash == base.hash);
  // Loss: the same seed draws the same losses; another seed others.
  const Scenario lossy = test::with(plain, {"faults.links=[{loss: 0.3}]"});
  const EpisodeResult a = episode(lossy), b = episode(lossy);
  CHECK(a.hash == b.hash);
  CHECK(a.lost_exchanges == b.lost_exchanges);
  CHECK(a.lost_exchanges > 0);
  CHECK(a.lost_positions > 0);
  CHECK(a.hash != base.hash);
  CHECK(a.covered);
  // Losing everything for decisions is like never hearing anyone: every view lost.
  const EpisodeResult all = episode(test::with(plain, {"faults.links=[{loss: 1}]"}));
  CHECK(all.delayed_exchanges == 0);
  const EpisodeResult deaf = episode(test::with(plain, {"faults.partitions=[{groups: [[0], [1], [2]]}]"}));
  CHECK(deaf.hash == all.hash);  // a partition into singletons cuts what loss 1 loses
  CHECK(deaf.lost_exchanges == all.lost_exchanges);
  // A window: nothing outside it.
  const EpisodeResult late = episode(test::with(plain, {"faults.links=[{loss: 1, start: 1000}]"}));
  CHECK(late.hash == base.hash);
  const EpisodeResult other_episode = episode(test::with(plain, {"faults.links=[{loss: 1, episode: 3}]"}));
  CHECK(other_episode.hash == base.hash);  // episode 0 runs here
  // Delay: later views and positions, counted; a zero delay is none.
  const EpisodeResult d = episode(test::with(plain, {"faults.links=[{delay: 2}]"}));
  CHECK(d.delayed_exchanges > 0);
  CHECK(d.delayed_positions > 0);
  CHECK(d.hash != base.hash);
  CHECK(episode(test::with(plain, {"faults.links=[{delay: 0}]"})).hash == base.hash);
  // One direction only: agent 2 hears agent 0 late, nobody else is touched.
  const EpisodeResult one = episode(test::with(plain, {"faults.links=[{from: 0, to: 2, delay: 3}]"}));
  CHECK(one.delayed_exchanges > 0);
  CHECK(one.delayed_exchanges < d.delayed_exchanges);
  // The draw is a pure function of its key.
  CHECK(keyed_uniform(1, 2, 3, 4, 5) == keyed_uniform(1, 2, 3, 4, 5));
  CHECK(keyed_uniform(1, 2, 3, 4, 5) != keyed_uniform(1, 2, 3, 4, 6));
}

TEST_CASE("a lost UAV leaves the physics and the links, the living complete the coverage", "[faults]") {
  const Scenario plain = test::paper(50);
  const EpisodeResult base = episode(plain);
  for (const char* cells : {"recover", "keep"}) {
    INFO(cells);
    const Scenario s =
        test::with(plain, {"faults.processes=[{agent: 1, kill: {episode: 0, time: 40}}]", std::string("faults.lost_cells=") + cells});
    const EpisodeResult r = episode(s);
    REQUIRE(r.lost_agents.size() == 1);
    CHECK(r.lost_agents[0].agent == 1);
    CHECK(r.lost_agents[0].tick == 80);
    CHECK(r.lost_agents[0].cause == LossCause::Scripted);
    CHECK(r.covered);
    CHECK(r.T > base.T);  // two UAVs take longer
    for (const Visit& v : r.agents[1].visits) CHECK(v.tick < 80);  // nothing after its loss
    REQUIRE(r.alive_at_end.size() == 3);
    CHECK(r.alive_at_end[1] == 0);
  }
  // Recover: what only agent 1 knew is covered again, so coverage takes longer than keep.
  const EpisodeResult rec = episode(test::with(plain, {"faults.processes=[{agent: 1, kill: {episode: 0, time: 40}}]"}));
  const EpisodeResult keep = episode(test::with(
      plain, {"faults.processes=[{agent: 1, kill: {episode: 0, time: 40}}]", "faults.lost_cells=keep"}));
  CHECK(rec.T >= keep.T);
  // Everyone lost: the episode ends there, uncovered.
  const EpisodeResult none = episode(test::with(
      plain, {"faults.processes=[{agent: 0, kill: {episode: 0, time: 5}}, {agent: 1, kill: {episode: 0, time: 5}}, "
              "{agent: 2, kill: {episode: 0, time: 5}}]"}));
  CHECK_FALSE(none.covered);
  CHECK(none.ticks == 11);
  CHECK(none.R == 0.0);
}

TEST_CASE("scripted kills and restarts decide who flies each episode of a training", "[faults][training]") {
  const Scenario s = load_scenario(test::source_dir() + "/scenarios/faults/restart.yaml", {"training.stop_unchanged=0"});
  const ProcessSchedule sched(s);
  CHECK(sched.kill_tick(1, 5) == 60);
  CHECK(sched.alive_at_start(1, 5));
  CHECK_FALSE(sched.alive_at_start(1, 6));
  CHECK_FALSE(sched.alive_at_start(1, 7));
  CHECK(sched.alive_at_start(1, 8));
  CHECK(sched.restarts_at(1, 8));
  CHECK(sched.alive_mask(3, 6) == std::vector<char>{1, 0, 1});
  CHECK(sched.alive_mask(3, 9).empty());
  Engine e(s, Algorithm::Miq);
  Team team(e, Algorithm::Miq, s.seed);
  TrainOptions o;
  o.max_episodes = 6;  // learning episodes 1..6 and the greedy test 7: agent 1 is lost in 5, absent in 6 and 7
  o.stop_unchanged = 0;
  const TrainResult r = train(e, team, s.agents.initial_positions, o);
  REQUIRE(r.faults.size() == 1);
  CHECK(r.faults[0].episode == 5);
  const std::size_t at7 = team.learner(1).table().size();  // what it learnt in episodes 1..5
  CHECK(at7 > 0);
  // Episode 8: agent 1 comes back with an empty table, as a new process would.
  o.max_episodes = 8;
  Engine e2(s, Algorithm::Miq);
  Team t2(e2, Algorithm::Miq, s.seed);
  const TrainResult r2 = train(e2, t2, s.agents.initial_positions, o);
  CHECK(t2.learner(1).table().size() < at7);
  CHECK(r2.history.size() == 8);
}
