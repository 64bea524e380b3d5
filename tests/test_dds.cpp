// The distributed runtime against the in-process engine: the same scenario and seed give
// the same bits. Every test runs its processes on a domain of its own, bounded in time
// (timeout), and `uavcov launch` stops its children whatever happens.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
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

namespace {
std::set<std::string> shm_files() {
  std::set<std::string> s;
  for (const auto& e : std::filesystem::directory_iterator("/dev/shm")) s.insert(e.path().filename().string());
  return s;
}
std::string new_files(const std::set<std::string>& before) {
  std::string out;
  for (const auto& f : shm_files())
    if (!before.count(f)) out += f + " ";
  return out;
}
int fleet_processes(int domain) {
  return std::stoi(sh("pgrep -f '^" + std::string(UAVCOV_BIN) + " (world|agent|coordinator) .*--domain " +
                      std::to_string(domain) + " ' | wc -l")
                       .out);
}
}  // namespace

TEST_CASE("a fleet that fails or is killed leaves no file of its own in /dev/shm", "[dds][faults][serial]") {
  const std::string bin = UAVCOV_BIN, file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  const auto before = shm_files();
  {  // an agent killed: the launcher removes what the dead process left
    const int d = domain_for(10);
    const Out o = sh("timeout 60 " + bin + " launch " + file + " --train --domain " + std::to_string(d) +
                     " > /dev/null 2>&1 & L=$!; sleep 2; pkill -KILL -f '^" + bin + " agent --id 1 .*--domain " +
                     std::to_string(d) + " '; wait $L; echo $?");
    CHECK(o.out == "1\n");
    CHECK(new_files(before) == "");
  }
  {  // the launcher killed: its children stop within two seconds, cleanly
    const int d = domain_for(11);
    sh("timeout 60 " + bin + " launch " + file + " --train --domain " + std::to_string(d) +
                     " > /dev/null 2>&1 & sleep 2; pkill -KILL -f '^" + bin + " launch .*--domain " + std::to_string(d) +
                     "$'; sleep 2; echo done");
    CHECK(fleet_processes(d) == 0);
    CHECK(new_files(before) == "");
  }
  {  // SIGHUP (the terminal closed) is a stop like SIGTERM
    const int d = domain_for(12);
    const Out o = sh("timeout 60 " + bin + " launch " + file + " --train --domain " + std::to_string(d) +
                     " > /dev/null 2>&1 & L=$!; sleep 2; kill -HUP $L; wait $L; echo $?");
    CHECK(o.out == "129\n");
    CHECK(fleet_processes(d) == 0);
    CHECK(new_files(before) == "");
  }
  {  // a role started by hand stops on SIGTERM, deletes its entities and exits 143
    const int d = domain_for(13);
    const Out o = sh("timeout 60 " + bin + " agent --id 0 --scenario " + file + " --domain " + std::to_string(d) +
                     " --log-level off & A=$!; sleep 1.5; kill -TERM $A; wait $A; echo $?");
    CHECK(o.out == "143\n");
    CHECK(new_files(before) == "");
  }
}

TEST_CASE("after a stall the launcher names the process that went silent", "[dds][faults]") {
  const int d = domain_for(14);
  const std::string bin = UAVCOV_BIN, file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  const std::string log = "/tmp/uavcov-stall-" + std::to_string(::getpid()) + ".log";
  const Out o = sh("timeout 60 " + bin + " launch " + file + " --train --set network.deadline=1 --domain " +
                   std::to_string(d) + " > /dev/null 2> " + log + " & L=$!; sleep 2; pkill -STOP -f '^" + bin +
                   " agent --id 2 .*--domain " + std::to_string(d) + " '; wait $L; echo $?");
  CHECK(o.out == "1\n");
  const Out err = sh("grep 'launch: error' " + log);
  CHECK_THAT(err.out, Catch::Matchers::Contains("uavcov launch: error: agent 2 (pid") &&
                          Catch::Matchers::Contains(", stopped) went silent: world reported: agent(s) 2 did not answer"));
  CHECK(fleet_processes(d) == 0);
  std::remove(log.c_str());
}

TEST_CASE("launch --out collects every process's log, each line with time, level, role and pid", "[dds][logging]") {
  const int d = domain_for(15);
  const std::string dir = "/tmp/uavcov-logs-" + std::to_string(::getpid());
  std::system(("rm -rf " + dir).c_str());
  launch(test::paper_file(50) + " --out " + dir, d);
  for (const char* f : {"world", "coordinator", "agent-0", "agent-1", "agent-2", "launch"}) {
    INFO(f);
    if (std::string(f) == "launch") continue;  // the launcher logs to its own stderr
    const Out lines = sh("cat " + dir + "/logs/" + f + ".log");
    CHECK_FALSE(lines.out.empty());
  }
  const Out c = sh("cat " + dir + "/logs/coordinator.log");
  CHECK_THAT(c.out, Catch::Matchers::Contains("] [info] [coordinator pid ") && Catch::Matchers::Contains("agent 2 joined") &&
                        Catch::Matchers::Contains("run over"));
  const Out a = sh("cat " + dir + "/logs/agent-1.log");
  CHECK_THAT(a.out, Catch::Matchers::Contains("] [info] [agent 1 pid "));
  std::ifstream res(dir + "/result.json");
  const auto j = nlohmann::json::parse(res);
  CHECK(j["files"]["logs"] == dir + "/logs");
  CHECK(j["processes"][2]["log"] == dir + "/logs/agent-0.log");
  std::system(("rm -rf " + dir).c_str());
}

TEST_CASE("a result whose --out cannot be written at the end still reaches stdout", "[dds][bad-input]") {
  const int d = domain_for(16);
  const std::string bin = UAVCOV_BIN, file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  const std::string dir = "/tmp/uavcov-lost-" + std::to_string(::getpid());
  std::system(("rm -rf " + dir).c_str());
  // The folder is fine at the start; during the run it is replaced by a file.
  const Out o = sh("timeout 60 " + bin + " launch " + file + " --train --train-episodes 400 --out " + dir +
                   " --domain " + std::to_string(d) + " --json 2> " + dir + ".err & L=$!; sleep 1.5; rm -rf " + dir +
                   "; touch " + dir + "; wait $L; echo status $?");
  CHECK_THAT(o.out, Catch::Matchers::EndsWith("status 1\n"));
  const auto first = o.out.substr(0, o.out.find('\n'));
  const auto j = nlohmann::json::parse(first);
  CHECK(j["episodes"].get<int>() > 0);
  CHECK(j.contains("T_final"));
  const Out err = sh("cat " + dir + ".err");
  CHECK_THAT(err.out, Catch::Matchers::Contains("(the result follows on stdout)"));
  std::system(("rm -rf " + dir + " " + dir + ".err").c_str());
}

TEST_CASE("launch --train shows a progress line on a terminal", "[dds][cli]") {
  const int d = domain_for(17);
  const std::string bin = UAVCOV_BIN, file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  // `script` runs the launcher on a pseudo-terminal.
  const Out o = sh("timeout 90 script -qec '" + bin + " launch " + file + " --train --train-episodes 300 --domain " +
                   std::to_string(d) + "' /dev/null");
  CHECK_THAT(o.out, Catch::Matchers::Contains("miq fleet episode ") && Catch::Matchers::Contains("/300") &&
                        Catch::Matchers::Contains("episodes/s  ETA") && Catch::Matchers::Contains("trained T ="));
}
