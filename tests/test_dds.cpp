// The distributed runtime against the in-process engine: the same scenario and seed give
// the same bits. Every test runs its processes on a domain of its own, bounded in time
// (timeout), and `uavcov launch` stops its children whatever happens.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include "helpers.h"
#include "uavcov/dds/bus.h"
#include "uavcov/engine.h"
#include "uavcov/eval.h"
#include "uavcov/report.h"
#include "uavcov/training.h"

using namespace uavcov;

namespace {
// A domain no other test (or launch) on this host holds, for the life of this test process.
int domain_for(int) { return uavcov::dds::reserve_domain(); }

using Out = test::Shell;
Out sh(const std::string& cmd) { return test::shell(cmd); }

nlohmann::json launch(const std::string& args, int domain) {
  const Out o = sh("timeout 120 " + std::string(UAVCOV_BIN) + " launch " + args + " --json --domain " +
                   std::to_string(domain));
  INFO(o.out);
  REQUIRE(o.status == 0);
  return nlohmann::json::parse(o.out);
}

std::string checksums(Team& t) {
  std::string s;
  for (int i = 0; i < t.size(); ++i) s += (i ? "," : "") + hex64(table_checksum(t.learner(i).table()));
  return s;
}
}  // namespace

TEST_CASE("one untrained episode over DDS is bit-identical to the in-process engine", "[dds]") {
  for (int rc : {10, 50}) {
    const Scenario s = test::paper(rc);
    Engine e(s, Algorithm::Miq);
    const EpisodeResult r = e.run(initial_positions(s, s.seed, 0));
    const auto j = launch(test::paper_file(rc), domain_for(rc));
    CHECK(j["trajectory_hash"] == hex64(r.hash));
    CHECK(j["T"].get<double>() == r.T);
    CHECK(j["ticks"] == r.ticks);
    CHECK(j["decisions"] == r.decisions);
    CHECK(j["conflicts"] == r.conflicts);
    CHECK(j["agents"] == episode_json(r, e.grid())["agents"]);
    REQUIRE(j["processes"].size() == 5);
    CHECK(j["processes"][0]["role"] == "world");
    CHECK(j["processes"][1]["role"] == "coordinator");
    CHECK(j["processes"][4]["id"] == 2);
  }
}

TEST_CASE("several untrained episodes over DDS match eval", "[dds]") {
  const Scenario s = test::paper(20);
  Engine e(s, Algorithm::Miq);
  const EvalResult ev = evaluate(e, s.seed, 4);
  const auto j = launch(test::paper_file(20) + " --episodes 4", domain_for(3));
  CHECK(j["T_mean"].get<double>() == ev.T_mean);
  CHECK(j["T_var"].get<double>() == ev.T_var);
  for (int k = 0; k < 4; ++k) CHECK(j["runs"][k]["trajectory_hash"] == hex64(ev.runs[static_cast<std::size_t>(k)].hash));
}

TEST_CASE("MI-Q training over DDS learns exactly as in-process: history, test episode, Q-tables", "[dds][miq]") {
  const Scenario s = load_scenario(test::source_dir() + "/scenarios/paper/fixed-start.yaml", {});
  Engine e(s, Algorithm::Miq);
  const auto starts = initial_positions(s, s.seed, 0);
  const EpisodeResult untrained = e.run(starts);
  Team team(e, Algorithm::Miq, s.seed);
  TrainOptions o;
  o.max_episodes = 60;
  o.stop_unchanged = s.training.stop_unchanged;
  const TrainResult r = train(e, team, starts, o);
  const auto j = launch(test::source_dir() + "/scenarios/paper/fixed-start.yaml --train --train-episodes 60", domain_for(4));
  CHECK(j["T_untrained"].get<double>() == untrained.T);
  CHECK(j["history"].get<std::vector<double>>() == r.history);
  CHECK(j["final"]["trajectory_hash"] == hex64(r.final_episode.hash));
  CHECK(j["T_final"].get<double>() == r.final_episode.T);
  CHECK(j["q_checksums"] == checksums(team));
}

TEST_CASE("MC-Q training over DDS, with neighbours' ξ exchanged, learns exactly as in-process", "[dds][mcq]") {
  // r_c = 50 m: no back-propagation; r_c = 20 m: Algorithm 3 on. MC-Q converges (T
  // unchanged 10 times) within about 55 episodes; the neighbours' answers enter (5.2).
  for (int rc : {50, 20}) {
    const Scenario s = test::with(load_scenario(test::source_dir() + "/scenarios/paper/fixed-start.yaml", {}),
                                  {"comm.radius=" + std::to_string(rc)});
    Engine e(s, Algorithm::Mcq);
    const auto starts = initial_positions(s, s.seed, 0);
    const EpisodeResult untrained = e.run(starts);
    Team team(e, Algorithm::Mcq, s.seed);
    TrainOptions o;
    o.max_episodes = s.mcq.episodes;
    o.stop_unchanged = s.training.stop_unchanged;
    const TrainResult r = train(e, team, starts, o);
    const auto j = launch(test::source_dir() + "/scenarios/paper/fixed-start.yaml --set comm.radius=" +
                              std::to_string(rc) + " --algo mcq --train",
                          domain_for(7));
    CHECK(j["T_untrained"].get<double>() == untrained.T);
    CHECK(j["history"].get<std::vector<double>>() == r.history);
    CHECK(j["converged"] == r.converged);
    CHECK(j["final"]["trajectory_hash"] == hex64(r.final_episode.hash));
    CHECK(j["q_checksums"] == checksums(team));
  }
}

TEST_CASE("a fleet's --save is a checkpoint that in-process --resume continues exactly", "[dds][persist]") {
  for (const char* algo : {"miq", "mcq"}) {
    const std::string file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
    const std::string dir = "/tmp/uavcov-fleet-ck-" + std::to_string(::getpid()) + algo;
    std::system(("rm -rf " + dir).c_str());
    launch(file + " --algo " + algo + " --train --train-episodes 20 --save " + dir, domain_for(8));
    const std::string bin = UAVCOV_BIN;
    const Out resumed = sh(bin + " train --json --algo " + algo + " --scenario " + file + " --episodes 40 --resume " + dir);
    const Out straight = sh(bin + " train --json --algo " + algo + " --scenario " + file + " --episodes 40");
    REQUIRE(resumed.status == 0);
    REQUIRE(straight.status == 0);
    const auto a = nlohmann::json::parse(resumed.out), b = nlohmann::json::parse(straight.out);
    CHECK(a["history"] == b["history"]);
    CHECK(a["q_checksums"] == b["q_checksums"]);
    CHECK(a["final"]["trajectory_hash"] == b["final"]["trajectory_hash"]);
    std::system(("rm -rf " + dir).c_str());
  }
}

TEST_CASE("a late agent process is waited for, not skipped", "[dds]") {
  const Scenario s = test::paper(50);
  Engine e(s, Algorithm::Miq);
  const EpisodeResult r = e.run(initial_positions(s, s.seed, 0));
  const int domain = domain_for(5);
  const std::string bin = UAVCOV_BIN, file = test::paper_file(50), d = " --domain " + std::to_string(domain);
  const std::string dir = "/tmp/uavcov-late-" + std::to_string(::getpid());
  std::system(("mkdir -p " + dir).c_str());
  // World, coordinator and agents 0 and 1 now; agent 2 three seconds later.
  const std::string cmd = "cd " + dir + " && (timeout 60 " + bin + " world --scenario " + file + d + " & timeout 60 " +
                          bin + " agent --id 0 --scenario " + file + d + " & timeout 60 " + bin +
                          " agent --id 1 --scenario " + file + d + " & (sleep 3; timeout 60 " + bin +
                          " agent --id 2 --scenario " + file + d + ") & timeout 60 " + bin +
                          " coordinator --json --scenario " + file + d + " > result.json; wait)";
  const auto t0 = std::chrono::steady_clock::now();
  const Out o = sh(cmd);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  REQUIRE(o.status == 0);
  const Out res = sh("cat " + dir + "/result.json");
  const auto j = nlohmann::json::parse(res.out);
  CHECK(j["trajectory_hash"] == hex64(r.hash));
  CHECK(j["discovery_s"].get<double>() >= 2.5);  // it waited for agent 2
  CHECK(took >= 3.0);
  std::system(("rm -rf " + dir).c_str());
}

TEST_CASE("launch stops every process and says which one died", "[dds][faults]") {
  const int domain = domain_for(6);
  const std::string file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  const std::string log = "/tmp/uavcov-died-" + std::to_string(::getpid()) + ".log";
  // A long training; agent 1 is killed after two seconds.
  const std::string cmd = "timeout 60 " + std::string(UAVCOV_BIN) + " launch " + file + " --train --domain " +
                          std::to_string(domain) + " > /dev/null 2> " + log + " & L=$!; sleep 2; " +
                          "pkill -KILL -f '^" + std::string(UAVCOV_BIN) + " agent --id 1 .*--domain " +
                          std::to_string(domain) + " '; wait $L; echo $?";
  const Out o = sh(cmd);
  CHECK(o.out == "1\n");
  const Out err = sh("cat " + log);
  CHECK_THAT(err.out, Catch::Matchers::Contains("uavcov launch: error: agent 1 (pid") &&
                          Catch::Matchers::Contains("was killed by signal Killed; stopped the other processes"));
  // Nothing of this run is left behind.
  const Out left = sh("pgrep -f '^" + std::string(UAVCOV_BIN) + " .*--domain " + std::to_string(domain) + " ' | wc -l");
  CHECK(left.out == "0\n");
  std::remove(log.c_str());
}

TEST_CASE("Ctrl-C on launch stops every process", "[dds][faults]") {
  const int domain = domain_for(9);
  const std::string file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  const std::string cmd = "timeout 60 " + std::string(UAVCOV_BIN) + " launch " + file + " --train --domain " +
                          std::to_string(domain) + " > /dev/null 2>&1 & L=$!; sleep 2; kill -INT $L; wait $L; echo $?";
  const Out o = sh(cmd);
  CHECK(o.out == "130\n");
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const Out left = sh("pgrep -f '^" + std::string(UAVCOV_BIN) + " .*--domain " + std::to_string(domain) + " ' | wc -l");
  CHECK(left.out == "0\n");
}
