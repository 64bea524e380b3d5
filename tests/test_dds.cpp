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
using Out = test::Shell;
Out sh(const std::string& cmd);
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

TEST_CASE("a UAV process that dies does not stop the fleet: it is lost within about a second", "[dds][faults]") {
  const int domain = domain_for(6);
  const std::string bin = UAVCOV_BIN, file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  const std::string dir = "/tmp/uavcov-died-" + std::to_string(::getpid());
  std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
  // A training; agent 1 is killed (SIGKILL) after two seconds.
  const Out o = sh("timeout 120 " + bin + " launch " + file + " --train --train-episodes 400 --json --out " + dir +
                   " --domain " + std::to_string(domain) + " > " + dir + "/out.json 2> " + dir + "/err.log & L=$!; sleep 2; " +
                   "pkill -KILL -f '^" + bin + " agent --id 1 .*--domain " + std::to_string(domain) + " '; wait $L; echo $?");
  CHECK(o.out == "0\n");
  std::ifstream in(dir + "/out.json");
  const auto j = nlohmann::json::parse(in);
  REQUIRE(j["lost_agents_detected"].size() == 1);
  CHECK(j["lost_agents_detected"][0]["agent"] == 1);
  CHECK(j["lost_agents_detected"][0]["cause"] == "died");
  CHECK(j["episodes"] == 400);  // the others trained on
  // Seen by the world within about a second of the kill (network.liveliness = 1 s).
  auto stamp_of = [](const std::string& line) {
    int h, m;
    double sec;
    REQUIRE(std::sscanf(line.c_str(), "[%*d-%*d-%*d %d:%d:%lf]", &h, &m, &sec) == 3);
    return h * 3600 + m * 60 + sec;
  };
  const Out killed = sh("grep 'was killed by signal Killed' " + dir + "/err.log | head -1");
  const Out seen = sh("grep 'agent 1 lost' " + dir + "/logs/world.log | head -1");
  REQUIRE_FALSE(killed.out.empty());
  REQUIRE_FALSE(seen.out.empty());
  const double delay = stamp_of(seen.out) - stamp_of(killed.out);
  INFO("detected after " << delay << " s");
  CHECK(delay < 2.5);
  CHECK(fleet_processes(domain) == 0);
  std::system(("rm -rf " + dir).c_str());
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


TEST_CASE("a fleet that fails or is killed leaves no file of its own in /dev/shm", "[dds][faults][serial]") {
  const std::string bin = UAVCOV_BIN, file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  const auto before = shm_files();
  {  // an agent killed (the fleet carries on): the launcher removes what the dead process left
    const int d = domain_for(10);
    const Out o = sh("timeout 60 " + bin + " launch " + file + " --train --train-episodes 300 --domain " + std::to_string(d) +
                     " > /dev/null 2>&1 & L=$!; sleep 2; pkill -KILL -f '^" + bin + " agent --id 1 .*--domain " +
                     std::to_string(d) + " '; wait $L; echo $?");
    CHECK(o.out == "0\n");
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

TEST_CASE("a stopped agent is lost and the fleet goes on, a stopped world is named and stops it", "[dds][faults]") {
  const std::string bin = UAVCOV_BIN, file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  {
    const int d = domain_for(14);
    const std::string out = "/tmp/uavcov-stall-" + std::to_string(::getpid()) + ".json";
    const Out o = sh("timeout 90 " + bin + " launch " + file + " --train --train-episodes 300 --json --set network.deadline=1 --domain " +
                     std::to_string(d) + " > " + out + " 2> /dev/null & L=$!; sleep 2; pkill -STOP -f '^" + bin +
                     " agent --id 2 .*--domain " + std::to_string(d) + " '; wait $L; echo $?");
    CHECK(o.out == "0\n");
    std::ifstream in(out);
    const auto j = nlohmann::json::parse(in);
    REQUIRE(j["lost_agents_detected"].size() == 1);
    CHECK(j["lost_agents_detected"][0]["agent"] == 2);
    // SIGSTOP stops Fast DDS's threads too: its liveliness lapses as if it had died.
    CHECK(j["lost_agents_detected"][0]["cause"] == "died");
    CHECK(fleet_processes(d) == 0);  // the stopped process was ended after the run
    std::remove(out.c_str());
  }
  {
    const int d = domain_for(18);
    const std::string log = "/tmp/uavcov-stallw-" + std::to_string(::getpid()) + ".log";
    const Out o = sh("timeout 60 " + bin + " launch " + file + " --train --set network.deadline=1 --domain " +
                     std::to_string(d) + " > /dev/null 2> " + log + " & L=$!; sleep 2; pkill -STOP -f '^" + bin +
                     " world .*--domain " + std::to_string(d) + " '; wait $L; echo $?");
    CHECK(o.out == "1\n");
    const Out err = sh("grep 'launch: error' " + log);
    CHECK_THAT(err.out, Catch::Matchers::Contains("uavcov launch: error: world (pid") &&
                            Catch::Matchers::Contains(", stopped) went silent: ") &&
                            Catch::Matchers::Contains("no heartbeat from the world"));
    CHECK(fleet_processes(d) == 0);
    std::remove(log.c_str());
  }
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

TEST_CASE("faulted runs over DDS are bit-identical to in-process: losses, delays, partitions, a lost UAV", "[dds][faults]") {
  const std::string dir = test::source_dir() + "/scenarios/faults/";
  for (const char* f : {"agent-loss", "loss30", "delay3", "partition"}) {
    INFO(f);
    const Scenario s = load_scenario(dir + f + ".yaml", {});
    Engine e(s, Algorithm::Miq);
    const EpisodeResult r = e.run(initial_positions(s, s.seed, 0));
    const auto j = launch(dir + f + ".yaml", domain_for(20));
    CHECK(j["trajectory_hash"] == hex64(r.hash));
    CHECK(j["T"].get<double>() == r.T);
    CHECK(j["lost_exchanges"] == r.lost_exchanges);
    CHECK(j["delayed_positions"] == r.delayed_positions);
    CHECK(j["lost_agents"] == lost_agents_json(r.lost_agents));
    CHECK(j["faults"] == faults_json(s));
  }
  // Several episodes with every link fault at once.
  const std::string links = "faults.links=[{loss: 0.3}, {from: 0, to: 2, delay: 2, start: 10, end: 60}]";
  const std::string parts = "faults.partitions=[{groups: [[0], [1, 2]], start: 20, end: 80}]";
  const std::string all = dir + "loss30.yaml --set '" + links + "' --set '" + parts + "' --episodes 3";
  const Scenario s = load_scenario(dir + "loss30.yaml", {links, parts});
  Engine e(s, Algorithm::Miq);
  const EvalResult ev = evaluate(e, s.seed, 3);
  const auto j = launch(all, domain_for(21));
  for (int k = 0; k < 3; ++k) CHECK(j["runs"][k]["trajectory_hash"] == hex64(ev.runs[static_cast<std::size_t>(k)].hash));
}

TEST_CASE("a scripted loss and restart during training is bit-identical over DDS, both learners", "[dds][faults]") {
  const std::string file = test::source_dir() + "/scenarios/faults/restart.yaml";
  for (Algorithm algo : {Algorithm::Miq, Algorithm::Mcq}) {
    INFO(algorithm_name(algo));
    const Scenario s = load_scenario(file, {});
    Engine e(s, algo);
    Team team(e, algo, s.seed);
    TrainOptions o;
    o.max_episodes = 20;
    o.stop_unchanged = s.training.stop_unchanged;
    const TrainResult r = train(e, team, s.agents.initial_positions, o);
    const auto j = launch(file + " --algo " + algorithm_name(algo) + " --train --train-episodes 20", domain_for(22));
    CHECK(j["history"].get<std::vector<double>>() == r.history);
    CHECK(j["final"]["trajectory_hash"] == hex64(r.final_episode.hash));
    CHECK(j["q_checksums"] == checksums(team));
    REQUIRE(j["lost_agents"].size() == 1);
    CHECK(j["lost_agents"][0]["episode"] == 5);
    CHECK(j["lost_agents"][0]["cause"] == "scripted");
    // The launcher started agent 1 again: two processes for it in the list.
    int agent1 = 0;
    for (const auto& p : j["processes"]) agent1 += p.value("id", -1) == 1;
    CHECK(agent1 == 2);
  }
}

TEST_CASE("a scripted stall shorter than the deadline changes nothing, a longer one loses the agent", "[dds][faults]") {
  const std::string file = test::source_dir() + "/scenarios/paper/rc50.yaml";
  const Scenario s = test::paper(50);
  Engine e(s, Algorithm::Miq);
  const EpisodeResult r = e.run(initial_positions(s, s.seed, 0));
  const auto short_stall =
      launch(file + " --set network.deadline=3 --set 'faults.processes=[{agent: 2, stall: {episode: 0, time: 20, seconds: 1}}]'",
             domain_for(23));
  CHECK(short_stall["trajectory_hash"] == hex64(r.hash));  // a stall is wall time only: in-process it does nothing
  CHECK(short_stall["lost_agents"].empty());
  const auto long_stall =
      launch(file + " --set network.deadline=1 --set 'faults.processes=[{agent: 2, stall: {episode: 0, time: 20, seconds: 4}}]'",
             domain_for(24));
  REQUIRE(long_stall["lost_agents"].size() == 1);
  CHECK(long_stall["lost_agents"][0]["agent"] == 2);
  CHECK(long_stall["lost_agents"][0]["cause"] == "silent");
  CHECK(long_stall["covered"] == true);
}

TEST_CASE("kill -9 of the coordinator during training loses no completed episode: resume equals a run that never crashed",
          "[dds][faults][persist]") {
  const std::string bin = UAVCOV_BIN, file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  for (const char* algo : {"miq", "mcq"}) {
    INFO(algo);
    const int d = domain_for(25);
    const std::string dir = "/tmp/uavcov-crash-" + std::to_string(::getpid()) + algo;
    std::system(("rm -rf " + dir).c_str());
    const std::string common = file + " --algo " + algo + " --train --train-episodes 300 --set training.stop_unchanged=0";
    // The coordinator dies at some moment of the training (checkpoints every 25 episodes).
    const Out crash = sh("timeout 120 " + bin + " launch " + common + " --save " + dir + " --checkpoint-every 25 --domain " +
                         std::to_string(d) + " > /dev/null 2> " + dir + ".err & L=$!; sleep 3; pkill -KILL -f '^" + bin +
                         " coordinator .*--domain " + std::to_string(d) + " '; wait $L; echo $?");
    CHECK(crash.out == "1\n");
    const Out line = sh("grep 'launch: error' " + dir + ".err");
    CHECK_THAT(line.out, Catch::Matchers::Contains("coordinator (pid") && Catch::Matchers::Contains("was killed by signal Killed"));
    const Out ck = sh("cat " + dir + "/training.json");
    REQUIRE_FALSE(ck.out.empty());
    const auto saved = nlohmann::json::parse(ck.out);
    const int at = saved["episodes"].get<int>();
    CHECK(at > 0);
    CHECK(at % 25 == 0);
    const auto resumed = launch(common + " --resume " + dir, domain_for(26));
    const Out straight = sh(bin + " train --json --scenario " + file + " --algo " + algo +
                            " --episodes 300 --set training.stop_unchanged=0");
    REQUIRE(straight.status == 0);
    const auto s = nlohmann::json::parse(straight.out);
    CHECK(resumed["history"] == s["history"]);  // every episode once: none lost, none twice
    CHECK(resumed["q_checksums"] == s["q_checksums"]);
    CHECK(resumed["final"]["trajectory_hash"] == s["final"]["trajectory_hash"]);
    std::system(("rm -rf " + dir + " " + dir + ".err").c_str());
  }
}

TEST_CASE("a scripted coordinator crash stops the fleet with one line, and --resume continues it", "[dds][faults][persist]") {
  const std::string bin = UAVCOV_BIN, file = test::source_dir() + "/scenarios/faults/coordinator-crash.yaml";
  const std::string dir = "/tmp/uavcov-scripted-crash-" + std::to_string(::getpid());
  std::system(("rm -rf " + dir).c_str());
  const int d = domain_for(27);
  const Out crash = sh("timeout 120 " + bin + " launch " + file + " --train --train-episodes 60 --save " + dir +
                       " --domain " + std::to_string(d) + " > /dev/null 2> " + dir + ".err; echo $?");
  CHECK(crash.out == "1\n");
  const Out line = sh("grep 'launch: error' " + dir + ".err");
  CHECK_THAT(line.out, Catch::Matchers::Contains("coordinator (pid") &&
                           Catch::Matchers::Contains("(scripted: faults.processes); a checkpoint is continued with launch --train --resume DIR"));
  const auto saved = nlohmann::json::parse(sh("cat " + dir + "/training.json").out);
  CHECK(saved["episodes"] == 20);  // killed before episode 30: the checkpoint of 20 is the last complete one
  const auto resumed = launch(file + " --train --train-episodes 60 --resume " + dir, domain_for(28));
  const Out straight = sh(bin + " train --json --scenario " + file + " --episodes 60");
  const auto s = nlohmann::json::parse(straight.out);
  CHECK(resumed["history"] == s["history"]);
  CHECK(resumed["q_checksums"] == s["q_checksums"]);
  std::system(("rm -rf " + dir + " " + dir + ".err").c_str());
}

TEST_CASE("RTPS data messages dropped by the test transport are recovered: results stay bit-identical", "[dds][faults]") {
  const Scenario s = load_scenario(test::source_dir() + "/scenarios/paper/fixed-start.yaml", {});
  // Each dropped message costs a heartbeat period (50 ms) to recover: at 30 % an episode
  // takes seconds, so the training is short.
  for (const auto& [p, episodes] : std::vector<std::pair<const char*, int>>{{"0.1", 10}, {"0.3", 4}}) {
    INFO("test_loss " << p);
    Engine e(s, Algorithm::Miq);
    Team team(e, Algorithm::Miq, s.seed);
    TrainOptions o;
    o.max_episodes = episodes;
    o.stop_unchanged = s.training.stop_unchanged;
    const TrainResult r = train(e, team, s.agents.initial_positions, o);
    const auto j = launch(test::source_dir() + "/scenarios/paper/fixed-start.yaml --train --train-episodes " +
                              std::to_string(episodes) + " --set network.test_loss=" + p,
                          domain_for(29));
    CHECK(j["history"].get<std::vector<double>>() == r.history);
    CHECK(j["q_checksums"] == checksums(team));
    CHECK(j["final"]["trajectory_hash"] == hex64(r.final_episode.hash));
  }
}
