// The distributed runtime against the in-process engine: the same scenario and seed give
// the same bits. Every test runs its processes on a domain of its own, bounded in time
// (timeout), and `uavcov launch` stops its children whatever happens.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <cstdio>
#include <sstream>
#include <string>
#include <atomic>
#include <cmath>
#include <thread>

#include "helpers.h"
#include "uavcov/dds/bus.h"
#include "uavcov/dds/convert.h"
#include "uavcov/dds/security.h"
#include "uavcov/dds/trust.h"
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <map>
#include <mutex>
#include "uavcov/engine.h"
#include "uavcov/eval.h"
#include "uavcov/report.h"
#include "uavcov/training.h"

using namespace uavcov;
using Catch::Matchers::Contains;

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
// A domain for this test's own fleet: one no other test holds (test locks) and no launch
// holds now (its lock is free: `launch --domain D` takes it).
int domain_for(int) { return uavcov::test::free_domain(); }

using Out = test::Shell;
Out sh(const std::string& cmd) { return test::shell(cmd); }

// Shell: waits (up to 60 s) until the fleet of a `launch --out DIR` has started its run, so
// that a fault aimed at the run does not land in a slow start-up.
std::string wait_run(const std::string& dir) {
  return "for i in $(seq 600); do grep -qs ' starts$' " + dir + "/logs/coordinator.log && break; sleep 0.1; done; ";
}

nlohmann::json launch(const std::string& args, int domain) {
  const Out o = sh("timeout 300 " + std::string(UAVCOV_BIN) + " launch " + args + " --json --domain " +
                   std::to_string(domain));
  INFO(o.out);
  REQUIRE(o.status == 0);
  return nlohmann::json::parse(o.out);
}

// A training in-process from the scenario's initial positions: the reference a fleet's
// result must equal bit for bit.
struct Reference {
  Reference(const std::string& file, Algorithm algo, int episodes)
      : s(load_scenario(file, {})), e(s, algo), team(e, algo, s.seed) {
    TrainOptions o;
    o.max_episodes = episodes;
    o.stop_unchanged = s.training.stop_unchanged;
    r = train(e, team, s.agents.initial_positions, o);
  }
  Scenario s;
  Engine e;
  Team team;
  TrainResult r;
};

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
    CHECK(j["made"]["transport"] == "dds/udp");
    CHECK(j["made"]["security"] == "authenticated");  // launch's default: its own identities
    CHECK(j["made"]["overrides"] == nlohmann::json::array());
    // ... made in a folder of the run's own, removed with it.
    std::string dir;
    for (const auto& a : j["made"]["added_by_launch"])
      if (a.get<std::string>().rfind("security.dir=", 0) == 0) dir = a.get<std::string>().substr(13);
    CHECK_THAT(dir, Catch::Matchers::StartsWith("/tmp/uavcov-identities-"));
    CHECK_FALSE(std::filesystem::exists(dir));
    REQUIRE(j["processes"].size() == 5);
    CHECK(j["processes"][0]["role"] == "world");
    for (const auto& p : j["processes"]) CHECK(p["exit"]["cause"] == "ok");
    CHECK(j["processes"][1]["role"] == "coordinator");
    CHECK(j["processes"][4]["id"] == 2);
    CHECK(j["wall_profile"]["episodes"] == 1);
    CHECK(!j.contains("wall_profile_warm"));  // one episode: no warm-up to leave out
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

TEST_CASE("training.keep_best over DDS probes, snapshots and keeps exactly as in-process, for both learners", "[dds][keep-best]") {
  // Both cases keep the best snapshot, not the final tables (test_training.cpp).
  struct Case {
    std::string file, sets, algo;
    int episodes;
  };
  const std::vector<Case> cases = {
      {test::paper_file(50), "agents.initial_positions=[[14.17,39.17],[49.66,44.1],[16.3,48.29]]", "mcq", 8000},
      {test::source_dir() + "/scenarios/heldout/area-80x50.yaml", "", "miq", 100},
  };
  for (const Case& c : cases) {
    INFO(c.file << " " << c.algo);
    std::vector<std::string> sets = {"training.keep_best=true"};
    if (!c.sets.empty()) sets.push_back(c.sets);
    const Scenario s = load_scenario(c.file, sets);
    const Algorithm algo = parse_algorithm(c.algo);
    Engine e(s, algo);
    const auto starts = initial_positions(s, s.seed, 0);
    const EpisodeResult untrained = e.run(starts);
    Team team(e, algo, s.seed);
    TrainOptions o;
    o.max_episodes = c.episodes;
    o.stop_unchanged = s.training.stop_unchanged;
    o.untrained = &untrained;
    const TrainResult r = train(e, team, starts, o);
    REQUIRE(r.kept == Kept::Best);
    std::string args = c.file + " --algo " + c.algo + " --train --train-episodes " + std::to_string(c.episodes);
    for (const auto& x : sets) args += " --set " + x;
    const auto j = launch(args, domain_for(46));
    CHECK(j["history"].get<std::vector<double>>() == r.history);
    CHECK(j["T_final"].get<double>() == r.trained().T);
    CHECK(j["final"]["trajectory_hash"] == hex64(r.trained().hash));
    CHECK(j["keep_best"]["kept"] == "best");
    CHECK(j["keep_best"]["T_greedy_final"].get<double>() == r.final_episode.T);
    CHECK(j["keep_best"]["trajectory_hash_best"] == hex64(r.best_episode.hash));
    CHECK(j["keep_best"]["trajectory_hash_final"] == hex64(r.final_episode.hash));
    // Probes, greedy-best and the final test are episodes too: the fleet flew them all.
    CHECK(j["simulated_episodes"].get<std::size_t>() == 1 + r.history.size() + r.probes.size() + 2);
    // The run ends on the final tables, in-process and in the agents.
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
  const std::string bin = UAVCOV_BIN, file = test::paper_file(50);
  std::string d = " --domain " + std::to_string(domain);
  const std::string dir = "/tmp/uavcov-late-" + std::to_string(::getpid());
  std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
  // Secured, as roles started by hand are by default: one folder of `security init` for all.
  REQUIRE(sh(bin + " security init " + dir + "/sec --agents 3").status == 0);
  d += " --set security.dir=" + dir + "/sec";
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
  CHECK(j["made"]["security"] == "authenticated");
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
                   " --domain " + std::to_string(domain) + " > " + dir + "/out.json 2> " + dir + "/err.log & L=$!; " + wait_run(dir) + "sleep 1; " +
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
  // By the world during an episode, by the coordinator between episodes.
  const Out seen = sh("cat " + dir + "/logs/world.log " + dir + "/logs/coordinator.log | grep 'agent 1 lost' | sort | head -1");
  REQUIRE_FALSE(killed.out.empty());
  REQUIRE_FALSE(seen.out.empty());
  const double delay = stamp_of(seen.out) - stamp_of(killed.out);
  INFO("detected after " << delay << " s");
  CHECK(delay < 2.5);
  CHECK(fleet_processes(domain) == 0);
  std::system(("rm -rf " + dir).c_str());
}

std::string fleet_security(const std::string& prefix);

// `launch` of the fixed start with `role` run by the tests' roles binary with `flags`
// (roles_under_test.cpp, through launch --wrap) and `args`; `stderr_to` is where its stderr
// goes ("2>&1", "2>/dev/null").
Out faulted_launch(const std::string& role, const std::string& flags, const std::string& args, int domain,
                   const std::string& stderr_to) {
  return sh("timeout 120 " + std::string(UAVCOV_BIN) + " launch " + test::source_dir() + "/scenarios/paper/fixed-start.yaml " +
            args + " --wrap '" + role + "=" + UAVCOV_ROLES_BIN + " " + flags + "' --json --domain " +
            std::to_string(domain) + " " + stderr_to);
}

TEST_CASE("launch checks the security files before it starts anything: exit 2, one line", "[dds][bad-input]") {
  // issue 22: launch started every process, then failed with exit 1 and logged "agent 2 exited
  // ... the world carries on without it" for a set-up error.
  const std::string bin = UAVCOV_BIN;
  const Out none = sh(bin + " launch " + test::paper_file(50) +
                      " --set security.enabled=true --set security.dir=/nonexistent-sec 2>&1; echo \"status $?\"");
  CHECK_THAT(none.out, Contains("security.dir: '/nonexistent-sec' is not a folder") && Contains("status 2"));
  CHECK(none.out.find("carries on without it") == std::string::npos);
  CHECK(none.out.find("processes started") == std::string::npos);
  // Files made for 3 agents, a fleet of 4: agent-3's identity is missing.
  const std::string dir = fleet_security("/tmp/uavcov-test-security-few-");
  const Out few = sh(bin + " launch " + test::paper_file(50) + " --set agents.count=4 --set security.enabled=true --set security.dir=" +
                     dir + " 2>&1; echo \"status $?\"");
  CHECK_THAT(few.out, Contains("agent-3.pem") && Contains("status 2"));
  CHECK(few.out.find("processes started") == std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("launch --wrap runs a role under a command, and refuses a role that is none", "[dds][bad-input]") {
  const Out bad = sh(std::string(UAVCOV_BIN) + " launch " + test::paper_file(50) + " --wrap 'agent-3=valgrind' 2>&1");
  CHECK(bad.status == 2);
  CHECK_THAT(bad.out, Contains("--wrap agent-3=valgrind: give ROLE=COMMAND, ROLE one of world, coordinator, agent, agent-0..agent-2"));
  // A wrapper that runs the role it is given (env, from coreutils): the run is the same.
  const int d = domain_for(44);
  const auto j = launch(test::paper_file(50) + " --wrap 'agent=env UAVCOV_WRAPPED=1' --wrap 'world=env'", d);
  const Out ref = sh(std::string(UAVCOV_BIN) + " episode --json --scenario " + test::paper_file(50));
  CHECK(j["trajectory_hash"] == nlohmann::json::parse(ref.out)["trajectory_hash"]);
  // A wrapper that fails the world: the run failed, and its logs are kept and named.
  const Out failed = sh("timeout 60 " + std::string(UAVCOV_BIN) + " launch " + test::paper_file(50) +
                        " --wrap 'world=false' --domain " + std::to_string(d) + " 2>&1");
  CHECK(failed.status == 1);
  INFO(failed.out);
  const auto at = failed.out.find("the processes' logs are kept in ");
  REQUIRE(at != std::string::npos);
  const std::string kept = failed.out.substr(at + 32, failed.out.find('\n', at) - at - 32);
  CHECK(std::filesystem::is_directory(kept));
  std::filesystem::remove_all(std::filesystem::path(kept).parent_path());
}

TEST_CASE("a UAV process that dies between episodes is lost through its liveliness, not after the deadline", "[dds][faults]") {
  const int domain = domain_for(6);
  // Agent 1 dies when the reward of episode 5 reaches it: only the coordinator waits on it then.
  const Out o = faulted_launch("agent-1", "--die-at-reward 5", "--train --train-episodes 30", domain, "2>/dev/null");
  INFO(o.out);
  REQUIRE(o.status == 0);
  const auto j = nlohmann::json::parse(o.out);
  REQUIRE(j["lost_agents_detected"].size() == 1);
  CHECK(j["lost_agents_detected"][0]["agent"] == 1);
  CHECK(j["lost_agents_detected"][0]["episode"] == 5);
  CHECK(j["lost_agents_detected"][0]["cause"] == "died");  // "silent" would be the 21 s deadline
  CHECK(j["episodes"] == 30);
  CHECK(fleet_processes(domain) == 0);
}

TEST_CASE("a world that cannot end after the coordinator ended the run is stopped, and the result stands", "[dds][faults]") {
  // As a participant teardown that hangs in Fast DDS: the world logs "run over" and never exits.
  const int domain = domain_for(6);
  const std::string err = "/tmp/uavcov-hang-" + std::to_string(::getpid()) + ".err";
  const Out o = faulted_launch("world", "--hang-at-exit", "--episodes 2", domain, "2>" + err);
  const Out log = sh("cat " + err + "; rm -f " + err);
  INFO(log.out);
  REQUIRE(o.status == 0);
  CHECK(log.out.find("still runs 10 s after the coordinator ended the run: stopped") != std::string::npos);
  const auto j = nlohmann::json::parse(o.out);
  CHECK(j["runs"].size() == 2);
  CHECK(fleet_processes(domain) == 0);
}

TEST_CASE("a world report lost in transport ends the run with that reason instead of a wait that never ends", "[dds][faults]") {
  const int domain = domain_for(6);
  // Every process logs nothing: the launcher's line comes from the coordinator's exit record.
  const Out o = faulted_launch("world", "--drop-report 2", "--train --train-episodes 5 --set network.deadline=2 --log-level off",
                               domain, "2>&1");
  INFO(o.out);
  CHECK(o.status == 1);
  CHECK(o.out.find("uavcov launch: error: coordinator (pid") != std::string::npos);
  CHECK(o.out.find(") exited with status 1: the world finished episode 2 (its heartbeat says it waits for the next) but "
                   "its report did not arrive within network.deadline: lost in transport") != std::string::npos);
  CHECK(o.out.find("\"T_final\"") == std::string::npos);  // no result printed as if it were one
  CHECK(fleet_processes(domain) == 0);
}

TEST_CASE("the safety layer over DDS is bit-identical to in-process, and keeps its separation under a 5 s delay", "[dds][safety]") {
  const std::vector<std::string> o = {"comm.radius=10", "safety.enabled=true", "faults.links=[{delay: 5}]"};
  const Scenario s = load_scenario(test::paper_file(50), o);
  Engine e(s, Algorithm::Miq);
  const EpisodeResult r = e.run(initial_positions(s, s.seed, 0));
  CHECK(r.min_separation >= s.safety.min_separation - 1e-9);
  const auto j = launch(test::paper_file(50) + " --set comm.radius=10 --set safety.enabled=true --set 'faults.links=[{delay: 5}]'",
                        domain_for(14));
  CHECK(j["trajectory_hash"] == hex64(r.hash));
  CHECK(j["T"].get<double>() == r.T);
  CHECK(j["min_separation"].get<double>() == r.min_separation);
}

TEST_CASE("a fleet of more than 10 agents gets a discovery server of its own, a secured fleet always, and the world's wall "
          "profile adds up",
          "[dds][scale]") {
  // Above 10 agents simple discovery's lease announcements (every participant's to every
  // other, four per network.liveliness) cost more than the fleet's own traffic; a secured
  // fleet's handshakes between every pair hang too often (docs/security.md).
  const std::string bin = UAVCOV_BIN, file = test::paper_file(50);
  for (const auto& [n, secured] : std::vector<std::pair<int, bool>>{{10, false}, {12, false}, {3, true}, {12, true}}) {
    INFO(n << " agents" << (secured ? ", secured" : ""));
    std::vector<std::string> sets = {"agents.count=" + std::to_string(n), "area.width=100", "area.height=100"};
    if (!secured) sets.push_back("security.enabled=false");
    const Scenario s = load_scenario(file, sets);
    Engine e(s, Algorithm::Miq);
    EpisodeResult r[2] = {e.run(initial_positions(s, s.seed, 0)), e.run(initial_positions(s, s.seed, 1))};
    std::string args;
    for (const auto& x : sets) args += " --set " + x;
    const std::string err = "/tmp/uavcov-ds-" + std::to_string(::getpid()) + ".err";
    const Out l = sh("timeout 120 " + bin + " launch " + file + args + " --episodes 2 --json --domain " +
                     std::to_string(domain_for(38)) + " 2>" + err);
    const Out log = sh("cat " + err + "; rm -f " + err);
    INFO(log.out);
    REQUIRE(l.status == 0);
    CHECK((log.out.find("a discovery server of this run's own on 127.0.0.1:") != std::string::npos) == (n > 10 || secured));
    const auto j = nlohmann::json::parse(l.out);
    CHECK(j["made"]["security"] == (secured ? "authenticated" : "off"));
    REQUIRE(j["runs"].size() == 2);
    long ticks = 0, rounds = 0;
    for (int k = 0; k < 2; ++k) {
      CHECK(j["runs"][k]["trajectory_hash"] == hex64(r[k].hash));
      ticks += r[k].ticks;
      rounds += r[k].rounds;
    }
    // The profile counts what the episodes did; its times are wall time, only sane.
    const auto& p = j["wall_profile"];
    CHECK(p["ticks"].get<long>() == ticks);
    CHECK(p["rounds"].get<long>() == rounds);
    CHECK(p["rounds_per_tick"].get<double>() == Approx(static_cast<double>(rounds) / ticks));
    CHECK(p["requests_per_round"].get<double>() >= 1.0);
    CHECK(p["neighbours_per_request"].get<double>() > 0.0);  // the bench's bare fleet sends as many
    CHECK(p["neighbours_per_request"].get<double>() <= n - 1);
    CHECK(p["decision_ticks_per_tick"].get<double>() > 0.0);
    CHECK(p["decision_ticks_per_tick"].get<double>() <= p["rounds_per_tick"].get<double>());
    for (const char* k : {"fanout", "first_decision", "barrier", "between_rounds"}) CHECK(p["us_per_round"][k].get<double>() >= 0.0);
    CHECK(p["episodes_s"].get<double>() > 0.0);
    CHECK(p["episodes_s"].get<double>() <= j["wall_s"].get<double>());
    CHECK(p["us_per_tick"].get<double>() == Approx(p["episodes_s"].get<double>() * 1e6 / ticks));
    REQUIRE(p["host_cores_busy"].is_number());  // /proc/stat is there on Linux
    CHECK(p["host_cores_busy"].get<double>() > 0.0);
    CHECK(p["host_cpu_us_per_round"].get<double>() > 0.0);
    // The same without the run's first episode (its warm-up): the second episode's alone.
    REQUIRE(j.contains("wall_profile_warm"));
    const auto& w = j["wall_profile_warm"];
    CHECK(p["episodes"].get<long>() == 2);
    CHECK(w["episodes"].get<long>() == 1);
    CHECK(w["ticks"].get<long>() == r[1].ticks);
    CHECK(w["rounds"].get<long>() == r[1].rounds);
    CHECK(w["episodes_s"].get<double>() > 0.0);
    CHECK(w["episodes_s"].get<double>() < p["episodes_s"].get<double>());
    CHECK(w["us_per_tick"].get<double>() == Approx(w["episodes_s"].get<double>() * 1e6 / r[1].ticks));
  }
}

TEST_CASE("bench --dds's bare fleet asks its pongs from a process of its own, with a discovery server above 10", "[dds][scale]") {
  // uavcov dds-pong --bare-fleet: every round's answers come back, and nothing is left running;
  // above 30 pongs they start in waves, as launch's agents do.
  const std::string bin = UAVCOV_BIN;
  for (int n : {3, 12, 40}) {
    INFO(n << " pongs");
    const std::string err = "/tmp/uavcov-bare-" + std::to_string(::getpid()) + ".err";
    const Out o = sh("timeout 120 " + bin + " dds-pong --bare-fleet " + std::to_string(n) +
                     " --requests 1.6 --rounds 300 --neighbours 2.5 --words 3 --domain " + std::to_string(domain_for(43)) +
                     " 2>" + err);
    const Out log = sh("cat " + err + "; rm -f " + err);
    INFO(log.out);
    REQUIRE(o.status == 0);
    const auto j = nlohmann::json::parse(o.out);
    CHECK(j["rounds"].get<int>() == 300);
    CHECK(j["us_per_round"].get<double>() > 0.0);
    CHECK(j["host_cpu_us_per_round"].get<double>() > 0.0);
    // The fleet's messages: requests of 2 or 3 neighbours' maps, 2.5 on average. The pongs
    // answered with maps of 3 words: the asker refuses any other size (exit status above).
    CHECK(j["neighbours_per_request"].get<double>() == Approx(2.5).margin(0.01));
    CHECK((log.out.find("a discovery server of this run's own") != std::string::npos) == (n > 10));
  }
  CHECK(sh("pgrep -f '^" + bin + " dds-pong' | wc -l").out == "0\n");
}

TEST_CASE("a bare fleet's asker stopped by SIGTERM exits 143 at once and stops its pongs", "[dds]") {
  // Found on 2026-12-18: it went on waiting for answers after the stop, each wait returning at
  // once, a busy loop that outlived `timeout` by half an hour and skewed every measurement taken
  // meanwhile. The rounds would take minutes: it must end within seconds of the signal.
  const std::string bin = UAVCOV_BIN, d = std::to_string(domain_for(44));
  const Out o = sh("(" + bin + " dds-pong --bare-fleet 3 --requests 1.5 --rounds 1000000 --domain " + d +
                   " --log-level off >/dev/null & A=$!; sleep 4; kill -TERM $A; " +
                   "S=$(date +%s.%N); timeout 10 tail --pid=$A -f /dev/null || { pkill -9 -P $A; kill -9 $A; }; " +
                   "echo \"$(echo \"$(date +%s.%N) - $S\" | bc)\"; wait $A; echo $?)");
  INFO(o.out);
  std::istringstream in(o.out);
  double took = -1;
  int status = -1;
  in >> took >> status;
  CHECK(took < 5.0);  // a deadline for a process that never ends, not a speed target
  CHECK(status == 143);
  CHECK(sh("sleep 1; pgrep -f '^" + bin + " dds-pong --domain " + d + " ' | wc -l").out == "0\n");  // its pongs
}

TEST_CASE("bench --dds's bare fleet carries the fleet's messages: as many neighbours' maps per request, maps of the area's size",
          "[dds][serial]") {
  // [serial]: a whole bench (its fleets, bare fleets, lossy and secured fleets) with the host to itself.
  const std::string bin = UAVCOV_BIN;
  const Out o = sh("timeout 180 " + bin + " bench --dds --agents 3 --turns 1 --episodes 1 --json --log-level off");
  REQUIRE(o.status == 0);
  const auto j = nlohmann::json::parse(o.out);
  REQUIRE(j["fleets"].size() == 1);
  const auto& f = j["fleets"][0];
  REQUIRE(f.contains("bare_fleet"));
  const double fleet_neighbours = f["wall_profile"]["neighbours_per_request"].get<double>();
  CHECK(fleet_neighbours > 0.0);
  // What the asker sent, counted by it: the fleet's average, to within one neighbour over its rounds.
  CHECK(f["bare_fleet"]["neighbours_per_request"].get<double>() == Approx(fleet_neighbours).margin(0.01));
  const Scenario s = test::paper(50);
  const Grid g(s.area.width, s.area.height, s.sensing_radius);
  CHECK(f["bare_fleet"]["map_words"].get<std::size_t>() == CellSet(g.cells()).words().size());
  // The runtime's own work was measured on the fleet's very episodes, and is some of a round.
  CHECK(f["own_work_matches_fleet"] == true);
  CHECK(f["own_work_us_per_round"].get<double>() > 0.0);
  CHECK(f["own_work_us_per_round"].get<double>() < f["wall_us_per_round"].get<double>());
  // The goals' ratios of issue 21, in turn.
  REQUIRE(j["in_turn"].size() == 1);
  for (const char* k : {"fleet_to_bare", "fleet_to_floor", "bare_to_floor", "own_work_to_bare", "fleet_in_episodes_to_bare"})
    CHECK(j["in_turn"][0].contains(k));
}

TEST_CASE("bench --dds stopped by SIGTERM exits 143 and leaves no pong behind", "[dds][serial]") {
  // [serial]: it counts every dds-pong on the host. The signal lands in a fleet, a bare fleet or
  // a round trip; the bench stops at its next step, and the round trip's pong stops with it.
  // A bench that took the stop for a failed fleet would go on to its next fleets (each launch
  // logs "processes started"): at most the one starting as the signal came may follow it.
  // (How many came before depends on the machine's speed: 2 here, 5 on a fast CI host.)
  const std::string bin = UAVCOV_BIN, err = "/tmp/uavcov-bench-stop-" + std::to_string(::getpid()) + ".err";
  const Out o = sh("(" + bin + " bench --dds --agents 3 --turns 2 --episodes 1 --log-level off >/dev/null 2>" + err +
                   " & A=$!; sleep 3; N=$(grep -c 'processes started' " + err +
                   "); kill -TERM $A; timeout 60 tail --pid=$A -f /dev/null || kill -9 $A; wait $A; echo $? $N)");
  const Out launches = sh("grep -c 'processes started' " + err + "; rm -f " + err);
  INFO(o.out);
  REQUIRE(o.out.size() > 4);
  CHECK(o.out.substr(0, 4) == "143 ");
  const int before = std::stoi(o.out.substr(4));
  CHECK(std::stoi(launches.out) - before <= 1);
  CHECK(sh("sleep 1; pgrep -f '^" + bin + " dds-pong' | wc -l").out == "0\n");
}

TEST_CASE("40 agent processes on one host start ten times in a row, each run bit-identical to in-process", "[dds][scale]") {
  // Above 10 agents `launch` starts a discovery server of the run's own, and above 30 it
  // starts the agents in waves: Fast DDS 2.9.1's simple discovery aborts with this many
  // processes on one host (PDP.cpp:1140).
  const std::string bin = UAVCOV_BIN, file = test::paper_file(50);
  const std::string sets = " --set agents.count=40 --set area.width=150 --set area.height=150";
  const Scenario s = load_scenario(file, {"agents.count=40", "area.width=150", "area.height=150"});
  Engine e(s, Algorithm::Miq);
  const EpisodeResult r = e.run(initial_positions(s, s.seed, 0));
  const auto before = shm_files();
  int ok = 0;
  for (int k = 0; k < 10; ++k) {
    INFO("launch " << k);
    const std::string err = "/tmp/uavcov-40-" + std::to_string(::getpid()) + ".err";
    const Out l = sh("timeout 300 " + bin + " launch " + file + sets + " --json --domain " + std::to_string(domain_for(20)) +
                     " 2>" + err);
    const Out log = sh("cat " + err + "; rm -f " + err);
    INFO(log.out);
    CHECK(l.status == 0);
    CHECK_THAT(log.out, Catch::Matchers::Contains("a discovery server of this run's own on 127.0.0.1:"));
    if (l.status != 0) continue;
    const auto j = nlohmann::json::parse(l.out);
    CHECK(j["trajectory_hash"] == hex64(r.hash));
    CHECK(j["lost_agents_detected"].empty());
    ok += j["trajectory_hash"] == hex64(r.hash) && j["lost_agents_detected"].empty();
  }
  CHECK(ok == 10);
  CHECK(sh("pgrep -f '^/usr/bin/fast-discovery-server -i 0 -l 127.0.0.1' | wc -l").out == "0\n");  // stopped with each run
  CHECK(new_files(before) == "");  // and its shared-memory files removed
}

TEST_CASE("100 agent processes on one host run an episode bit-identical to in-process", "[dds][scale100]") {
  // Each role has a participant id of its own (dds::participant_id_of). With the ids Fast
  // DDS 2.9.1 picks by trying ports, processes started at the same instant got crossed ports
  // and one of them never discovered anyone: 6 of 6 launches of 100 agents failed.
  const std::string bin = UAVCOV_BIN, file = test::paper_file(50);
  const std::vector<std::string> sets = {"agents.count=100", "area.width=300", "area.height=300"};
  const Scenario s = load_scenario(file, sets);
  Engine e(s, Algorithm::Miq);
  const EpisodeResult r = e.run(initial_positions(s, s.seed, 0));
  std::string args;
  for (const auto& x : sets) args += " --set " + x;
  const int domain = domain_for(40);
  const std::string err = "/tmp/uavcov-100-" + std::to_string(::getpid()) + ".err";
  const Out l = sh("timeout 300 " + bin + " launch " + file + args + " --json --domain " + std::to_string(domain) + " 2>" + err);
  const Out log = sh("tail -c 3000 " + err + "; rm -f " + err);
  INFO(log.out);
  REQUIRE(l.status == 0);
  const auto j = nlohmann::json::parse(l.out);
  CHECK(j["trajectory_hash"] == hex64(r.hash));
  CHECK(j["T"].get<double>() == r.T);
  CHECK(j["lost_agents_detected"].empty());
  CHECK(fleet_processes(domain) == 0);
}

TEST_CASE("a coordinator that cannot start its run names every role and topic it still waits for", "[dds][bad-input]") {
  // Alone on its domain: nobody joins and none of its topics match.
  const Out o = sh("timeout 60 " + std::string(UAVCOV_BIN) + " coordinator --insecure --json --episodes 1 --domain " +
                   std::to_string(domain_for(42)) + " --set network.discovery_timeout=1.5 2>&1");
  INFO(o.out);
  CHECK(o.status == 3);
  CHECK_THAT(o.out, Catch::Matchers::Contains("waited network.discovery_timeout = 1.5"));
  CHECK_THAT(o.out, Catch::Matchers::Contains(" s for: world, agent 0, agent 1, agent 2; uavcov_episode_control matched 0 of 4; "
                                              "uavcov_episodic_reward matched 0 of 3; uavcov_episode_report matched 0 of 1; "
                                              "the status topics of agents 0, 1, 2 not matched"));
}

TEST_CASE("Ctrl-C on launch stops every process, and launch without --out leaves no folder of logs behind", "[dds][faults]") {
  const int domain = domain_for(9);
  const std::string file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  const std::string cmd = "timeout 60 " + std::string(UAVCOV_BIN) + " launch " + file + " --train --domain " +
                          std::to_string(domain) + " > /dev/null 2>&1 & L=$!; sleep 2; kill -INT $L; wait $L; echo $?; echo $L";
  const Out o = sh(cmd);
  std::istringstream lines(o.out);
  std::string status, pid;
  std::getline(lines, status);
  std::getline(lines, pid);
  CHECK(status == "130");
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const Out left = sh("pgrep -f '^" + std::string(UAVCOV_BIN) + " .*--domain " + std::to_string(domain) + " ' | wc -l");
  CHECK(left.out == "0\n");
  CHECK_FALSE(std::filesystem::exists("/tmp/uavcov-launch-" + pid));  // interrupted: the user has what it printed
  // A run that succeeded: its logs' folder goes too.
  const Out ok = sh("timeout 60 " + std::string(UAVCOV_BIN) + " launch " + file + " --domain " + std::to_string(domain) +
                    " > /dev/null 2>&1 & L=$!; wait $L; echo $?; echo $L");
  std::istringstream ok_lines(ok.out);
  std::getline(ok_lines, status);
  std::getline(ok_lines, pid);
  CHECK(status == "0");
  CHECK_FALSE(std::filesystem::exists("/tmp/uavcov-launch-" + pid));
}


TEST_CASE("a fleet that fails or is killed leaves no file of its own in /dev/shm", "[dds][faults][serial]") {
  const std::string bin = UAVCOV_BIN, file = test::source_dir() + "/scenarios/paper/fixed-start.yaml --set network.transport=shm_udp";
  const auto before = shm_files();
  {  // an agent killed (the fleet carries on): the launcher removes what the dead process left
    const int d = domain_for(10);
    const std::string dir = "/tmp/uavcov-shmkill-" + std::to_string(::getpid());
    std::system(("rm -rf " + dir).c_str());
    const Out o = sh("timeout 60 " + bin + " launch " + file + " --train --train-episodes 300 --out " + dir + " --domain " +
                     std::to_string(d) + " > /dev/null 2>&1 & L=$!; " + wait_run(dir) + "sleep 1; pkill -KILL -f '^" + bin +
                     " agent --id 1 .*--domain " + std::to_string(d) + " '; wait $L; echo $?");
    std::system(("rm -rf " + dir).c_str());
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
    const Out o = sh("timeout 60 " + bin + " agent --insecure --id 0 --scenario " + file + " --domain " + std::to_string(d) +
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
    const std::string dir = out + ".d";
    std::system(("rm -rf " + dir).c_str());
    const Out o = sh("timeout 90 " + bin + " launch " + file + " --train --train-episodes 300 --json --set network.deadline=1 --out " +
                     dir + " --domain " + std::to_string(d) + " > " + out + " 2> /dev/null & L=$!; " + wait_run(dir) +
                     "sleep 1; pkill -STOP -f '^" + bin +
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
    std::system(("rm -rf " + dir).c_str());
  }
  {
    const int d = domain_for(18);
    const std::string log = "/tmp/uavcov-stallw-" + std::to_string(::getpid()) + ".log";
    const std::string dir = log + ".d";
    std::system(("rm -rf " + dir).c_str());
    // The launcher learns who went silent from the coordinator's exit record.
    const Out o = sh("timeout 60 " + bin + " launch " + file + " --train --set network.deadline=1 --out " + dir + " --domain " +
                     std::to_string(d) + " > /dev/null 2> " + log + " & L=$!; " + wait_run(dir) + "sleep 1; pkill -STOP -f '^" + bin +
                     " world .*--domain " + std::to_string(d) + " '; wait $L; echo $?");
    CHECK(o.out == "1\n");
    const Out err = sh("grep 'launch: error' " + log);
    CHECK_THAT(err.out, Catch::Matchers::Contains("uavcov launch: error: world (pid") &&
                            Catch::Matchers::Contains(", stopped) went silent: ") &&
                            Catch::Matchers::Contains("no heartbeat from the world"));
    const auto record = nlohmann::json::parse(sh("cat " + dir + "/logs/coordinator.exit.json").out);
    CHECK(record["cause"] == "silent");
    CHECK(record["silent"] == "world");
    CHECK(record["status"] == 3);
    CHECK(record["role"] == "coordinator");
    CHECK(fleet_processes(d) == 0);
    std::remove(log.c_str());
    std::system(("rm -rf " + dir).c_str());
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
  CHECK_THAT(c.out, Catch::Matchers::Contains("] [info] [coordinator pid ") && Catch::Matchers::Contains("agent 2 (pid ") &&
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

TEST_CASE("the planners over DDS are bit-identical to in-process, and re-plan a lost UAV's cells alike",
          "[dds][sweep][route][faults]") {
  // Three episodes at r_c = 10 m; then agent 1 lost 40 s into the episode (agent-loss.yaml) at
  // r_c = 50 and 10 m: the living agents re-divide (sweep) or re-plan (route) from the alive
  // set the world sends, each in its own process.
  for (const Algorithm algo : {Algorithm::Sweep, Algorithm::Route}) {
    const std::string name = algorithm_name(algo);
    INFO("--algo " << name);
    const Scenario s = test::paper(10);
    Engine e(s, algo);
    const EvalResult ev = evaluate(e, s.seed, 3);
    const auto j = launch(test::paper_file(10) + " --algo " + name + " --episodes 3", domain_for(30));
    CHECK(j["algo"] == name);
    for (int k = 0; k < 3; ++k) CHECK(j["runs"][k]["trajectory_hash"] == hex64(ev.runs[static_cast<std::size_t>(k)].hash));
    const std::string loss = test::source_dir() + "/scenarios/faults/agent-loss.yaml";
    for (const char* rc : {"50", "10"}) {
      INFO("r_c = " << rc);
      const Scenario f = load_scenario(loss, {std::string("comm.radius=") + rc});
      Engine ef(f, algo);
      const EpisodeResult r = ef.run(initial_positions(f, f.seed, 0));
      REQUIRE(r.lost_agents.size() == 1);
      REQUIRE(r.covered);
      const auto jf = launch(loss + " --algo " + name + " --set comm.radius=" + rc, domain_for(31));
      CHECK(jf["trajectory_hash"] == hex64(r.hash));
      CHECK(jf["T"].get<double>() == r.T);
      CHECK(jf["lost_agents"] == lost_agents_json(r.lost_agents));
    }
  }
}

TEST_CASE("a scripted loss and restart during training is bit-identical over DDS, both learners", "[dds][faults]") {
  const std::string file = test::source_dir() + "/scenarios/faults/restart.yaml";
  for (Algorithm algo : {Algorithm::Miq, Algorithm::Mcq}) {
    INFO(algorithm_name(algo));
    Reference ref(file, algo, 20);
    const TrainResult& r = ref.r;
    Team& team = ref.team;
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

TEST_CASE("a scripted restart long after the kill rejoins at the episode the script names, not once it is ready",
          "[dds][faults]") {
  // launch starts the new process at once after the kill; it is ready long before episode
  // 390 (a few hundred episodes of 3 UAVs take a few seconds). Before 2026-12-18 the
  // coordinator let it fly from the episode after it was ready, and episodes 2..389 differed.
  const std::string file = test::source_dir() + "/scenarios/faults/restart.yaml";
  const std::string script = "faults.processes=[{agent: 1, kill: {episode: 1, time: 30}}, {agent: 1, restart: {episode: 390}}]";
  const Scenario s = test::with(load_scenario(file, {}), {script});
  Engine e(s, Algorithm::Miq);
  const EvalResult ev = evaluate(e, s.seed, 400);
  const auto j = launch(file + " --episodes 400 --set '" + script + "'", domain_for(26));
  REQUIRE(j["runs"].size() == 400);
  int differ = 0, first = -1;
  for (std::size_t k = 0; k < 400; ++k)
    if (j["runs"][k]["trajectory_hash"] != hex64(ev.runs[k].hash)) {
      ++differ;
      if (first < 0) first = static_cast<int>(k);
    }
  INFO("first episode that differs from in-process: " << first);
  CHECK(differ == 0);
  CHECK(j["T_mean"].get<double>() == ev.T_mean);
  REQUIRE(j["lost_agents_detected"].size() == 1);
  CHECK(j["lost_agents_detected"][0]["episode"] == 1);
  int agent1 = 0;
  for (const auto& p : j["processes"]) agent1 += p.value("id", -1) == 1;
  CHECK(agent1 == 2);
  // Without agent 1 the episodes in between differ from those with it: the test can tell.
  const Scenario whole = test::with(load_scenario(file, {}), {"faults.processes=[]"});
  Engine e_whole(whole, Algorithm::Miq);
  CHECK(e_whole.run(initial_positions(whole, whole.seed, 100)).hash != ev.runs[100].hash);
}

TEST_CASE("a restarted agent's table is checkpointed with the run's count of learning episodes, as in-process, and resumed",
          "[dds][faults][persist]") {
  // Found on 2026-12-18: the first checkpoint after a scripted restart asked the new process
  // for its table as of the run's learning episodes. It held only those since its restart,
  // took the request for an error and died, and the run went on without it.
  const std::string file = test::source_dir() + "/scenarios/faults/restart.yaml";
  for (Algorithm algo : {Algorithm::Miq, Algorithm::Mcq}) {
    INFO(algorithm_name(algo));
    // Agent 1 is lost in episode 5 (that checkpoint is skipped) and back for episode 8: the
    // checkpoint of 10 holds its new table.
    Reference ref10(file, algo, 10), ref20(file, algo, 20);
    REQUIRE(ref10.r.history.size() == 10);
    const std::string dir = "/tmp/uavcov-restart-checkpoint-" + std::to_string(::getpid()) + algorithm_name(algo);
    std::filesystem::remove_all(dir);
    std::filesystem::remove_all(dir + "-in-process");
    const std::string common = file + " --algo " + algorithm_name(algo) + " --train";
    const auto j10 = launch(common + " --train-episodes 10 --save " + dir + " --checkpoint-every 5", domain_for(27));
    CHECK(j10["history"].get<std::vector<double>>() == ref10.r.history);
    CHECK(j10["lost_agents"].size() == 1);  // the scripted loss, and no other
    // The checkpoint of 10 is committed, and each of its tables is the file in-process
    // training writes.
    CHECK(read_checkpoint(dir, algo, ref10.s).episodes() == 10);
    ref10.team.save(dir + "-in-process", 10);
    for (int i = 0; i < 3; ++i) {
      INFO("agent " << i);
      const std::string fleet = test::read_all(agent_table_file(dir, i, 10));
      CHECK_FALSE(fleet.empty());
      CHECK(fleet == test::read_all(agent_table_file(dir + "-in-process", i, 10)));
    }
    // Resumed from it, the fleet ends as an uninterrupted run of 20 does.
    const auto j20 = launch(common + " --train-episodes 20 --resume " + dir, domain_for(27));
    CHECK(j20["history"].get<std::vector<double>>() == ref20.r.history);
    CHECK(j20["q_checksums"] == checksums(ref20.team));
    CHECK(j20["final"]["trajectory_hash"] == hex64(ref20.r.final_episode.hash));
    std::filesystem::remove_all(dir);
    std::filesystem::remove_all(dir + "-in-process");
  }
}

TEST_CASE("a fleet started from a checkpoint (--load) checkpoints its tables under the run's own count, as in-process",
          "[dds][persist]") {
  // Found on 2026-12-18: the agents counted the loaded table's learning episodes, the
  // coordinator the run's; at the first checkpoint every agent took the request for an error
  // and died.
  const std::string file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  for (Algorithm algo : {Algorithm::Miq, Algorithm::Mcq}) {
    INFO(algorithm_name(algo));
    const std::string a = "/tmp/uavcov-load-save-" + std::to_string(::getpid()) + algorithm_name(algo);
    for (const char* x : {"", "-b", "-in-process"}) std::filesystem::remove_all(a + x);
    const Scenario s = test::with(load_scenario(file, {}), {"training.stop_unchanged=0"});
    Engine e(s, algo);
    const auto starts = initial_positions(s, s.seed, 0);
    TrainOptions o;
    o.max_episodes = 10;
    Team first(e, algo, s.seed);
    const TrainResult r1 = train(e, first, starts, o);
    save_checkpoint(a, first, s, r1.history);
    Team second(e, algo, s.seed);
    second.load(a, 10);
    const TrainResult r2 = train(e, second, starts, o);
    second.save(a + "-in-process", 10);
    const auto j = launch(file + " --algo " + algorithm_name(algo) + " --set training.stop_unchanged=0 --train --train-episodes 10 --load " +
                              a + " --save " + a + "-b --checkpoint-every 5",
                          domain_for(28));
    CHECK(j["history"].get<std::vector<double>>() == r2.history);
    CHECK(j["q_checksums"] == checksums(second));
    CHECK(j["lost_agents"].empty());
    CHECK(read_checkpoint(a + "-b", algo, s).episodes() == 10);
    for (int i = 0; i < s.agents.count; ++i) {
      INFO("agent " << i);
      const std::string fleet = test::read_all(agent_table_file(a + "-b", i, 10));
      CHECK_FALSE(fleet.empty());
      CHECK(fleet == test::read_all(agent_table_file(a + "-in-process", i, 10)));
    }
    for (const char* x : {"", "-b", "-in-process"}) std::filesystem::remove_all(a + x);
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
                         std::to_string(d) + " > /dev/null 2> " + dir + ".err & L=$!; for i in $(seq 600); do [ -s " + dir +
                         "/training.json ] && break; sleep 0.1; done; sleep 1; pkill -KILL -f '^" + bin +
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
  const std::string file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  // Each dropped message costs a heartbeat period (50 ms) to recover: at 30 % an episode
  // takes seconds, so the training is short.
  for (const auto& [p, episodes] : std::vector<std::pair<const char*, int>>{{"0.1", 10}, {"0.3", 4}}) {
    INFO("test_loss " << p);
    Reference ref(file, Algorithm::Miq, episodes);
    const TrainResult& r = ref.r;
    Team& team = ref.team;
    const auto j = launch(file + " --train --train-episodes " + std::to_string(episodes) + " --set network.test_loss=" + p,
                          domain_for(29));
    CHECK(j["history"].get<std::vector<double>>() == r.history);
    CHECK(j["q_checksums"] == checksums(team));
    CHECK(j["final"]["trajectory_hash"] == hex64(r.final_episode.hash));
  }
}

namespace {
// A hostile participant on the fleet's domain, without security (issue 22's probe). Each
// attack is a bit of `attacks`:
//   Forge:    reads every topic it can (the run id, the ticks of the requests) and forges,
//             with the right run id, each sample an attacker would (issue 10's list);
//   Takeover: reads the joins (their participants) and sends the first CONTROL_START, binding
//             the world and the agents to itself as their coordinator;
//   Squat:    replays agent 1's genuine join from its own participant;
//   Flood:    writes forged decisions to every agent's decision topic as fast as it can.
class Intruder {
 public:
  enum Attack { Forge = 1, Takeover = 2, Squat = 4, Flood = 8, All = 15 };
  // `blind`: forges even without having read a run id (one it makes up).
  Intruder(int domain, int agents, bool blind = false, int attacks = Forge)
      : bus_(domain, uavcov::test::plain_network(), "intruder"), n_(agents), blind_(blind), attacks_(attacks) {
    // "intruder" is no role of the table: the table does not restrict its endpoints.
    using namespace uavcov::dds;
    control_r_ = bus_.reader(topic(TopicId::Control));
    control_w_ = bus_.writer(topic(TopicId::Control));
    report_w_ = bus_.writer(topic(TopicId::Report));
    reward_w_ = bus_.writer(topic(TopicId::Reward));
    join_w_ = bus_.writer(topic(TopicId::Join), 1);
    beat_w_ = bus_.writer(topic(TopicId::Heartbeat));
    join_r_.push_back(bus_.reader(topic(TopicId::Join), kSenderWorld));
    for (int i = 0; i < agents; ++i) {
      join_r_.push_back(bus_.reader(topic(TopicId::Join), i));
      req_r_.push_back(bus_.reader(topic(TopicId::Request), i));
      req_w_.push_back(bus_.writer(topic(TopicId::Request), i));
      dec_w_.push_back(bus_.writer(topic(TopicId::Decision), i));
      status_w_.push_back(bus_.writer(topic(TopicId::Status), i));
      xiq_w_.push_back(bus_.writer(topic(TopicId::XiQuery), i));
      xia_w_.push_back(bus_.writer(topic(TopicId::XiAnswer), i));
    }
  }
  void start() {
    thread_ = std::thread([this] { loop(); });
    if (attacks_ & Flood) flood_ = std::thread([this] { flood(); });
  }
  void stop() {
    done_ = true;
    if (thread_.joinable()) thread_.join();
    if (flood_.joinable()) flood_.join();
  }
  ~Intruder() { stop(); }
  long forged() const { return forged_; }
  long flooded() const { return flooded_; }
  long seen() const { return seen_; }  // the fleet's samples it read
  bool took_over() const { return took_over_; }
  long replayed() const { return replayed_; }
  std::string participant() const { return uavcov::dds::show(bus_.prefix()); }

 private:
  void flood() {
    using namespace uavcov::dds;
    msg::GammaDecision d;
    d.action(1);
    d.target(cell_msg(Cell{0, 0}));
    d.decision_case(msg::CASE_HOVER);
    d.gamma_map(std::vector<std::uint64_t>(1, ~0ULL));
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (!done_ && std::chrono::steady_clock::now() < until) {
      const std::uint64_t run = run_ != 0 ? run_.load() : 0x4242;
      for (int i = 0; i < n_; ++i) {
        d.header(stamp(run, episode_, 0, static_cast<std::int16_t>(i)));
        for (int k = 0; k < 100; ++k) dec_w_[static_cast<std::size_t>(i)]->write(&d);
        flooded_ += 100;
      }
    }
  }
  void loop() {
    using namespace uavcov::dds;
    // Before the run: a start with a made-up run id (nobody may adopt it).
    msg::EpisodeControl early;
    early.header(stamp(0x1234, 0, -1, kSenderCoordinator));
    early.command(msg::CONTROL_START);
    early.starts(std::vector<double>(2 * static_cast<std::size_t>(n_), 1.0));
    if (attacks_ & Forge) control_w_->write(&early);
    std::vector<int> tick(static_cast<std::size_t>(n_), 0);
    Members joined(n_);  // the participants of the joins it read
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (!done_ && std::chrono::steady_clock::now() < until) {
      drain_info<msg::EpisodeControl>(control_r_, [&](const msg::EpisodeControl& c, const fdds::SampleInfo& info) {
        if (prefix_of(info) == bus_.prefix()) return;  // its own forgeries
        if (c.header().run() != 0x1234 && c.header().run() != 0) {
          seen_ += 1;
          run_ = c.header().run();
          if (c.command() == msg::CONTROL_START) episode_ = c.header().episode();
        }
      });
      for (int i = 0; i < n_; ++i)
        drain_info<msg::DecisionRequest>(req_r_[static_cast<std::size_t>(i)],
                                         [&](const msg::DecisionRequest& r, const fdds::SampleInfo& info) {
                                      if (prefix_of(info) == bus_.prefix()) return;
                                      seen_ += 1;
                                      tick[static_cast<std::size_t>(i)] = r.header().tick();
                                    });
      for (std::size_t k = 0; k < join_r_.size(); ++k)
        drain_info<msg::Join>(join_r_[k], [&](const msg::Join& j, const fdds::SampleInfo& info) {
          if (prefix_of(info) == bus_.prefix()) return;
          seen_ += 1;
          joined.bind(k == 0 ? Members::world() : Members::agent(static_cast<int>(k) - 1), prefix_of(info));
          if (k == 2 && (attacks_ & Squat)) {  // agent 1's join, replayed as it came
            msg::Join copy = j;
            join_w_->write(&copy);
            replayed_ += 1;
          }
        });
      if ((attacks_ & Takeover) && !took_over_) {
        bool all = joined.bound(Members::world());
        for (int i = 0; i < n_; ++i) all = all && joined.bound(Members::agent(i));
        if (all) {  // everyone's participant is known: a start of its own run, as their coordinator
          Members m = joined;
          m.bind(Members::coordinator(), bus_.prefix());
          msg::EpisodeControl c;
          c.header(stamp(0x7a4e, 0, -1, kSenderCoordinator));
          c.command(msg::CONTROL_START);
          c.mode(msg::MODE_UNTRAINED);
          c.starts(std::vector<double>(2 * static_cast<std::size_t>(n_), 5.0));
          std::vector<std::int16_t> alive;
          for (int i = 0; i < n_; ++i) alive.push_back(static_cast<std::int16_t>(i));
          c.alive(alive);
          c.members(m.bytes());
          control_w_->write(&c);
          took_over_ = true;
        }
      }
      std::uint64_t run = run_;
      if (run == 0 && blind_) run = 0x4242;
      if (run == 0 || !(attacks_ & Forge)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        continue;
      }
      const std::uint32_t episode = episode_;
      for (int i = 0; i < n_; ++i) {
        const auto k = static_cast<std::size_t>(i);
        // An answer to the world's request before the real agent's.
        msg::GammaDecision d;
        d.header(stamp(run, episode, tick[k], static_cast<std::int16_t>(i)));
        d.action(1);
        d.target(cell_msg(Cell{0, 0}));
        d.decision_case(msg::CASE_HOVER);
        d.gamma_map(std::vector<std::uint64_t>(1, ~0ULL));
        dec_w_[k]->write(&d);
        // A decision from an agent that does not exist.
        d.header(stamp(run, episode, tick[k], 8));
        dec_w_[k]->write(&d);
        // A "learned" status.
        msg::AgentStatus st;
        st.header(stamp(run, episode, -1, static_cast<std::int16_t>(i)));
        st.kind(msg::STATUS_LEARNED);
        st.q_checksum(0xdead);
        status_w_[k]->write(&st);
        // Requests with a bogus tick and NaN / huge positions, one with a neighbour map of
        // the wrong size, and a flood of future-episode requests.
        msg::DecisionRequest r;
        r.header(stamp(run, episode, 99999, kSenderWorld));
        r.agent(static_cast<std::int16_t>(i));
        r.x(std::nan(""));
        r.y(1e300);
        req_w_[k]->write(&r);
        msg::NeighbourInfo nb;
        nb.id(static_cast<std::int16_t>((i + 1) % n_));
        nb.gamma_map(std::vector<std::uint64_t>(7, 0));
        r.header(stamp(run, episode, tick[k], kSenderWorld));
        r.x(10);
        r.y(10);
        r.neighbours({nb});
        req_w_[k]->write(&r);
        r.neighbours({});
        for (int f = 0; f < 5; ++f) {
          r.header(stamp(run, episode + 5 + static_cast<std::uint32_t>(f), 0, kSenderWorld));
          req_w_[k]->write(&r);
        }
        // MC-Q's ξ exchange: a query and an answer as another agent.
        msg::XiQuery q;
        q.header(stamp(run, 0, tick[k], static_cast<std::int16_t>((i + 1) % n_)));
        q.to(static_cast<std::int16_t>(i));
        q.action(2);
        xiq_w_[k]->write(&q);
        msg::XiAnswer a;
        a.header(stamp(run, 0, tick[k], static_cast<std::int16_t>((i + 1) % n_)));
        a.to(static_cast<std::int16_t>(i));
        a.query(1);
        a.experienced(true);
        a.xi(1e9);
        xia_w_[k]->write(&a);
      }
      // A report, a reward, a run over, a start with NaN starts, a join claiming agent 1,
      // the world's heartbeat.
      msg::EpisodeReport rep;
      rep.header(stamp(run, episode, 10, kSenderWorld));
      rep.T(5.0);
      rep.ticks(11);
      rep.covered(true);
      report_w_->write(&rep);
      msg::EpisodicReward w;
      w.header(stamp(run, episode, 10, kSenderCoordinator));
      w.R(64);
      w.T(5);
      w.ticks(11);
      reward_w_->write(&w);
      msg::EpisodeControl over;
      over.header(stamp(run, episode, -1, kSenderCoordinator));
      over.command(msg::CONTROL_RUN_OVER);
      control_w_->write(&over);
      msg::EpisodeControl nan;
      nan.header(stamp(run, episode + 1, -1, kSenderCoordinator));
      nan.command(msg::CONTROL_START);
      nan.starts(std::vector<double>(2 * static_cast<std::size_t>(n_), std::nan("")));
      control_w_->write(&nan);
      msg::Join j;
      join_msg(contract_of(Scenario{}, "agent 1", "miq"), 1, j);
      join_w_->write(&j);
      msg::Heartbeat hb;
      hb.header(stamp(run, episode, 0, kSenderWorld));
      beat_w_->write(&hb);
      forged_ += 1;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  uavcov::dds::Bus bus_;
  int n_;
  bool blind_;
  int attacks_;
  uavcov::dds::fdds::DataReader* control_r_;
  uavcov::dds::fdds::DataWriter *control_w_, *report_w_, *reward_w_, *join_w_, *beat_w_;
  std::vector<uavcov::dds::fdds::DataReader*> req_r_, join_r_;
  std::vector<uavcov::dds::fdds::DataWriter*> req_w_, dec_w_, status_w_, xiq_w_, xia_w_;
  std::atomic<bool> done_{false}, took_over_{false};
  std::atomic<std::uint64_t> run_{0};
  std::atomic<std::uint32_t> episode_{0};
  std::atomic<long> forged_{0}, flooded_{0}, seen_{0}, replayed_{0};
  std::thread thread_, flood_;
};
}  // namespace

namespace {
// A participant that only listens to discovery: every topic (and its type) some participant
// of the domain writes or reads.
class TopicSpy : public uavcov::dds::fdds::DomainParticipantListener {
 public:
  explicit TopicSpy(int domain) {
    namespace fdds = uavcov::dds::fdds;
    p_ = fdds::DomainParticipantFactory::get_instance()->create_participant(domain, fdds::PARTICIPANT_QOS_DEFAULT, this);
  }
  ~TopicSpy() override {
    if (p_) uavcov::dds::fdds::DomainParticipantFactory::get_instance()->delete_participant(p_);
  }
  void on_publisher_discovery(uavcov::dds::fdds::DomainParticipant*, eprosima::fastrtps::rtps::WriterDiscoveryInfo&& i) override {
    std::lock_guard<std::mutex> l(mu_);
    written_[i.info.topicName().to_string()] = i.info.typeName().to_string();
  }
  void on_subscriber_discovery(uavcov::dds::fdds::DomainParticipant*, eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& i) override {
    std::lock_guard<std::mutex> l(mu_);
    read_[i.info.topicName().to_string()] = i.info.typeName().to_string();
  }
  std::map<std::string, std::string> written() const {
    std::lock_guard<std::mutex> l(mu_);
    return written_;
  }
  std::map<std::string, std::string> read() const {
    std::lock_guard<std::mutex> l(mu_);
    return read_;
  }

 private:
  uavcov::dds::fdds::DomainParticipant* p_ = nullptr;
  mutable std::mutex mu_;
  std::map<std::string, std::string> written_, read_;
};
}  // namespace

TEST_CASE("every topic a fleet writes or reads is in the topic table, with the table's type", "[dds][topics]") {
  // An MC-Q training fleet makes every kind of endpoint (the ξ exchange too).
  const int d = domain_for(42);
  TopicSpy spy(d);
  // Without security, so that a plain participant sees the fleet's endpoints.
  const auto j = launch(test::source_dir() +
                            "/scenarios/paper/fixed-start.yaml --algo mcq --train --train-episodes 3 --set security.enabled=false",
                        d);
  CHECK(j["episodes"] == 3);
  CHECK(j["made"]["security"] == "off");
  const auto written = spy.written(), read = spy.read();
  REQUIRE(!written.empty());
  for (const auto* seen : {&written, &read})
    for (const auto& [name, type] : *seen) {
      INFO(name << " of type " << type);
      int index = -2;
      const uavcov::dds::TopicSpec* t = uavcov::dds::find_topic(name, 3, &index);
      REQUIRE(t != nullptr);
      CHECK(t->fleet);
      CHECK(type == t->type);
    }
  // And the table has no topic a fleet does not use: each fleet topic of every index of 3
  // agents is written by someone.
  for (const auto& t : uavcov::dds::topic_table()) {
    if (!t.fleet) continue;
    for (int index : t.indices(3)) {
      INFO(t.name(index));
      CHECK(written.count(t.name(index)) == 1);
    }
  }
}

TEST_CASE("a role may make only the endpoints the topic table gives it", "[dds][topics]") {
  using namespace uavcov::dds;
  const int d = domain_for(43);
  Bus agent(d, uavcov::test::plain_network(), "agent-1");
  CHECK(agent.writer(topic(TopicId::Decision), 1) != nullptr);
  CHECK(agent.reader(topic(TopicId::Request), 1) != nullptr);
  CHECK(agent.writer(topic(TopicId::XiQuery), 0) != nullptr);  // asking another agent
  CHECK_THROWS_WITH(agent.writer(topic(TopicId::XiQuery), 1), Contains("does not let agent-1 write uavcov_xi_query_1"));
  CHECK_THROWS_WITH(agent.reader(topic(TopicId::Request), 0), Contains("does not let agent-1 read uavcov_decision_request_0"));
  CHECK_THROWS_WITH(agent.writer(topic(TopicId::Control)), Contains("does not let agent-1 write uavcov_episode_control"));
  Bus world(d, uavcov::test::plain_network(), "world");
  CHECK(world.writer(topic(TopicId::Join), kSenderWorld) != nullptr);
  CHECK_THROWS_WITH(world.writer(topic(TopicId::Join), 0), Contains("does not let world write uavcov_join_0"));
  // The grants of DDS Security are the table's (security.cpp).
  const auto g = security::grant_for("agent-1", 3);
  CHECK(g.publish == std::vector<std::string>{"uavcov_gamma_decision_1", "uavcov_agent_status_1", "uavcov_join_1",
                                              "uavcov_xi_query_0", "uavcov_xi_query_2", "uavcov_xi_answer_0",
                                              "uavcov_xi_answer_2"});
  CHECK(g.subscribe == std::vector<std::string>{"uavcov_episode_control", "uavcov_decision_request_1", "uavcov_episodic_reward",
                                                "uavcov_heartbeat", "uavcov_xi_query_1", "uavcov_xi_answer_1"});
}

TEST_CASE("network.heartbeat_period sets every reliable writer's heartbeat period", "[dds]") {
  for (double h : {0.05, 0.2, 1.5}) {
    NetworkConfig net = uavcov::test::plain_network();
    net.heartbeat_period = h;
    uavcov::dds::Bus bus(domain_for(39), net, "bench-ping");
    auto* w = bus.writer(uavcov::dds::topic(uavcov::dds::TopicId::BenchPing));
    const auto& t = w->get_qos().reliable_writer_qos().times.heartbeatPeriod;
    CHECK(t.seconds + t.nanosec * 1e-9 == Approx(h).margin(1e-9));
  }
}

TEST_CASE("the build id of the contract names the commit the binary was built from", "[dds]") {
  // Taken at every build (idl/build_id.cmake), not when CMake configured the tree.
  const Out head = sh("git -C " + test::source_dir() + " rev-parse --short=12 HEAD 2>/dev/null");
  if (head.status != 0 || head.out.size() < 12) {
    WARN("not a git checkout: the build id says no-git");
    CHECK_THAT(uavcov::dds::build_id(), Catch::Matchers::Contains(" no-git "));
    return;
  }
  const std::string commit = head.out.substr(0, 12);
  INFO(uavcov::dds::build_id());
  CHECK_THAT(uavcov::dds::build_id(), Catch::Matchers::StartsWith("uavcov "));
  CHECK_THAT(uavcov::dds::build_id(), Catch::Matchers::Contains(" " + commit + " ") ||
                                          Catch::Matchers::Contains(" " + commit + "-dirty "));
}

TEST_CASE("each role's participant has the RTPS participant id of its role, and so its ports", "[dds]") {
  using uavcov::dds::participant_id_of;
  CHECK(participant_id_of(uavcov::dds::kSenderWorld) == 0);
  CHECK(participant_id_of(uavcov::dds::kSenderCoordinator) == 1);
  CHECK(participant_id_of(0) == 2);
  CHECK(participant_id_of(117) == uavcov::dds::kMaxParticipantId);
  CHECK(participant_id_of(118) == -1);  // the next domain's ports: Fast DDS picks
  CHECK(participant_id_of(-3) == -1);
  // The participant of agent 5 holds the metatraffic unicast port of id 7 (RTPS port
  // formula, docs/dds-notes.md 6): nobody else on this host can take it.
  const int domain = domain_for(41);
  NetworkConfig net = uavcov::test::plain_network();
  uavcov::dds::Bus bus(domain, net, "agent-5", participant_id_of(5));
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  REQUIRE(fd >= 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_ANY);
  a.sin_port = htons(static_cast<std::uint16_t>(7400 + 250 * domain + 10 + 2 * 7));
  const int rc = ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  const int err = errno;
  ::close(fd);
  CHECK(rc == -1);
  CHECK(err == EADDRINUSE);
}

TEST_CASE("a default launch holds a hostile participant's takeover, squatting, flood and forgeries: it reads nothing, "
          "nothing reaches the fleet, and the result is bit-identical to an undisturbed run",
          "[dds][trust][security]") {
  const std::string file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  for (Algorithm algo : {Algorithm::Miq, Algorithm::Mcq}) {
    INFO(algorithm_name(algo));
    Reference ref(file, algo, 150);
    const TrainResult& r = ref.r;
    Team& team = ref.team;
    const int d = domain_for(30);
    Intruder intruder(d, 3, true, Intruder::All);  // blind: it forges with a run id of its own
    intruder.start();
    const auto j = launch(file + " --algo " + algorithm_name(algo) + " --train --train-episodes 150", d);
    intruder.stop();
    CHECK(intruder.forged() > 10);
    CHECK(intruder.flooded() > 1000);
    CHECK(intruder.seen() == 0);  // not a join, a start or a request of the fleet reached it
    CHECK_FALSE(intruder.took_over());
    CHECK(j["made"]["security"] == "authenticated");
    CHECK(j["rejected"].dump() == "{}");  // and none of its samples reached the fleet
    CHECK(j["lost_agents"].empty());
    CHECK(j["history"].get<std::vector<double>>() == r.history);
    CHECK(j["q_checksums"] == checksums(team));
    CHECK(j["final"]["trajectory_hash"] == hex64(r.final_episode.hash));
  }
}

TEST_CASE("without security a hostile participant's takeover, squatting, flood or forgeries end the run naming it, "
          "never exit 0 with another result",
          "[dds][trust]") {
  const std::string file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  const std::vector<std::pair<int, std::string>> attacks = {
      {Intruder::Takeover, "takeover"}, {Intruder::Squat, "squatting"}, {Intruder::Flood, "flood"}, {Intruder::Forge, "forgeries"}};
  for (const auto& [attack, name] : attacks) {
    INFO(name);
    const int d = domain_for(30);
    Intruder intruder(d, 3, false, attack);
    intruder.start();
    const Out o = sh("timeout 120 " + std::string(UAVCOV_BIN) + " launch " + file +
                     " --algo miq --train --train-episodes 300 --set security.enabled=false --json --domain " +
                     std::to_string(d) + " 2>&1 >/dev/null | grep 'launch: error'");
    intruder.stop();
    INFO(o.out);
    if (attack == Intruder::Takeover) CHECK(intruder.took_over());
    if (attack == Intruder::Squat) CHECK(intruder.replayed() > 0);
    CHECK_THAT(o.out, Catch::Matchers::Contains(intruder.participant()) &&
                          Catch::Matchers::Contains("without DDS Security (security.enabled: false)"));
  }
}

// A fresh folder of DDS Security files (uavcov security init) for a fleet of 3 agents.
std::string fleet_security(const std::string& prefix) {
  const std::string dir = prefix + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  uavcov::dds::security::InitOptions o;
  o.agents = 3;
  uavcov::dds::security::init(dir, o);
  return dir;
}

TEST_CASE("a secured fleet learns bit-identically to in-process, and a participant without its certificates reads and injects "
          "nothing",
          "[dds][security]") {
  const std::string file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  const std::string dir = fleet_security("/tmp/uavcov-test-security-");
  Reference ref(file, Algorithm::Mcq, 60);
  const TrainResult& r = ref.r;
  Team& team = ref.team;
  const int d = domain_for(34);
  Intruder intruder(d, 3, true);  // plain: no security
  intruder.start();
  const auto j = launch(file + " --algo mcq --train --train-episodes 60 --set security.enabled=true --set security.dir=" + dir, d);
  intruder.stop();
  CHECK(intruder.forged() > 10);
  CHECK(intruder.seen() == 0);        // not one sample of the fleet reached it
  CHECK(j["rejected"].dump() == "{}");  // and none of its forgeries reached the fleet
  CHECK(j["made"]["security"] == "authenticated");
  CHECK(j["history"].get<std::vector<double>>() == r.history);
  CHECK(j["q_checksums"] == checksums(team));
  CHECK(j["final"]["trajectory_hash"] == hex64(r.final_episode.hash));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a process whose DDS Security handshake hangs before the run starts again with a new participant, and the run "
          "is unchanged",
          "[dds][security]") {
  const std::string file = test::source_dir() + "/scenarios/paper/rc50.yaml";
  const std::string dir = fleet_security("/tmp/uavcov-test-security-hang-");
  const int d = domain_for(36);
  // Each agent's first participant sees its handshake with the world as if it hung (the
  // roles binary's discovery view).
  const Out o = sh("timeout 120 " + std::string(UAVCOV_BIN) + " launch " + file + " --json --domain " + std::to_string(d) +
                   " --wrap 'agent=" + UAVCOV_ROLES_BIN + " --hide world' --set security.enabled=true --set security.dir=" +
                   dir + " --out " + dir + "/run");
  INFO(o.out);
  REQUIRE(o.status == 0);
  const auto j = nlohmann::json::parse(o.out);
  const Out ref = sh(std::string(UAVCOV_BIN) + " episode --json --scenario " + file);
  REQUIRE(ref.status == 0);
  CHECK(j["trajectory_hash"] == nlohmann::json::parse(ref.out)["trajectory_hash"]);
  // Each agent starts again once, naming the world (or the coordinator, when on a loaded host
  // its handshake with the coordinator had not completed by then either: seen 2026-12-22).
  for (int i = 0; i < 3; ++i)
    CHECK_THAT(sh("cat " + dir + "/run/logs/agent-" + std::to_string(i) + ".log").out,
               (Catch::Matchers::Contains("handshake with uavcov world has not completed") ||
                Catch::Matchers::Contains("handshake with uavcov coordinator has not completed")) &&
                   Catch::Matchers::Contains("starting again with a new participant (1 of 3)"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a process whose endpoints never match a participant discovered long ago starts again before the run",
          "[dds]") {
  const std::string file = test::source_dir() + "/scenarios/paper/rc50.yaml";
  const std::string dir = "/tmp/uavcov-test-hang-match-" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  const int d = domain_for(37);
  // Each agent's first participant sees its endpoints with the coordinator as if they never
  // matched (the Fast DDS 2.9.1 discovery race seen in CI), through the roles binary's view.
  // Without security: with it, the same view is a handshake that hangs (tested below).
  const Out o = sh("timeout 120 " + std::string(UAVCOV_BIN) + " launch " + file + " --set security.enabled=false --json --domain " + std::to_string(d) +
                   " --wrap 'agent=" + UAVCOV_ROLES_BIN + " --hide coordinator' --out " + dir);
  INFO(o.out);
  REQUIRE(o.status == 0);
  const Out ref = sh(std::string(UAVCOV_BIN) + " episode --json --scenario " + file);
  CHECK(nlohmann::json::parse(o.out)["trajectory_hash"] == nlohmann::json::parse(ref.out)["trajectory_hash"]);
  // Each agent starts again once, naming the coordinator (or the world, when on a loaded host
  // the world's endpoints have not matched either by then: seen once in CI, 2026-12-17).
  for (int i = 0; i < 3; ++i) {
    const std::string log = sh("cat " + dir + "/logs/agent-" + std::to_string(i) + ".log").out;
    INFO(log);
    CHECK((log.find("uavcov coordinator was discovered 4 s ago and its endpoints have still not matched") != std::string::npos ||
           log.find("uavcov world was discovered 4 s ago and its endpoints have still not matched") != std::string::npos));
    CHECK_THAT(log, Catch::Matchers::Contains("starting again with a new participant (1 of 3)"));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("with DDS Security an identity may write and read only its own topics", "[dds][security]") {
  const std::string dir = fleet_security("/tmp/uavcov-test-security-own-");
  NetworkConfig net;
  net.security_enabled = true;
  net.security = dir;
  const int d = domain_for(35);
  uavcov::dds::Bus agent2(d, net, "agent-2");
  using uavcov::dds::topic;
  using uavcov::dds::TopicId;
  CHECK(agent2.writer(topic(TopicId::Decision), 2) != nullptr);
  // The table itself refuses what it does not give agent 2; its permissions refuse the rest.
  CHECK_THROWS_WITH(agent2.writer(topic(TopicId::Decision), 1),
                    Catch::Matchers::Contains("the topic table does not let agent-2 write uavcov_gamma_decision_1"));
  // A participant of agent 2's files made without the table (Fast DDS's API, the QoS a Bus
  // would use): DDS Security's permissions refuse whatever they do not grant.
  {
    namespace fdds = uavcov::dds::fdds;
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    fdds::DomainParticipant* p = factory->create_participant(d, uavcov::dds::participant_qos(d, net, "agent-2"));
    REQUIRE(p != nullptr);
    fdds::Publisher* pub = p->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    fdds::Subscriber* sub = p->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    auto may_write = [&](TopicId id, int index) {
      fdds::TypeSupport type = topic(id).make_type();
      type.register_type(p);
      fdds::Topic* t = p->create_topic(topic(id).name(index), type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
      return t != nullptr && pub->create_datawriter(t, fdds::DATAWRITER_QOS_DEFAULT) != nullptr;
    };
    auto may_read = [&](TopicId id, int index) {
      fdds::TypeSupport type = topic(id).make_type();
      type.register_type(p);
      fdds::TopicDescription* t = p->lookup_topicdescription(topic(id).name(index));
      if (!t) t = p->create_topic(topic(id).name(index), type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
      return t != nullptr && sub->create_datareader(t, fdds::DATAREADER_QOS_DEFAULT) != nullptr;
    };
    CHECK(may_write(TopicId::Decision, 2));
    CHECK_FALSE(may_write(TopicId::Decision, 1));
    CHECK_FALSE(may_read(TopicId::Decision, 1));
    CHECK_FALSE(may_write(TopicId::Control, -1));
    CHECK_FALSE(may_write(TopicId::Join, 1));
    CHECK(may_read(TopicId::Control, -1));
    p->delete_contained_entities();
    factory->delete_participant(p);
  }
  // Files made for 3 agents do not cover a fourth.
  CHECK_THROWS_WITH(uavcov::dds::Bus(d, net, "agent-3"), Catch::Matchers::Contains("agent-3.pem"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("processes that cannot form one fleet are refused within seconds, naming who and what", "[dds][trust]") {
  const std::string bin = UAVCOV_BIN, file = test::paper_file(50);
  auto fleet = [&](const std::string& world, const std::string& a0, const std::string& a1, const std::string& a2,
                   const std::string& extra = "") {
    const int d = domain_for(31);
    const std::string dd = " --domain " + std::to_string(d) + " --log-level off --insecure";
    const std::string cmd = "(timeout 30 " + bin + " world --scenario " + file + world + dd + " & timeout 30 " + bin +
                            " agent --id 0 --scenario " + file + a0 + dd + " & timeout 30 " + bin + " agent --scenario " +
                            file + a1 + dd + " & timeout 30 " + bin + " agent --id 2 --scenario " + file + a2 + dd +
                            (extra.empty() ? std::string() : " & timeout 30 " + bin + " agent " + extra + " --scenario " + file + dd) +
                            " & sleep 0.5; S=$(date +%s.%N); timeout 30 " + bin + " coordinator --scenario " + file + dd +
                            " 2>&1; echo \"status $? after $(echo \"$(date +%s.%N) - $S\" | bc) s\"; sleep 1; pkill -f '" + dd +
                            "'; wait) 2>&1";
    return sh(cmd).out;
  };
  std::string o = fleet(" --set comm.radius=20", "", " --id 1", "");
  CHECK_THAT(o, Catch::Matchers::Contains("world (pid") &&
                    Catch::Matchers::Contains("runs another scenario: key comm.radius = 20 there, 50 here") &&
                    Catch::Matchers::Contains("status 2"));
  o = fleet("", " --seed 2", " --id 1", "");
  CHECK_THAT(o, Catch::Matchers::Contains("agent 0 (pid") && Catch::Matchers::Contains("key seed = 2 there, 1 here"));
  o = fleet("", "", " --id 1 --algo mcq", "");
  CHECK_THAT(o, Catch::Matchers::Contains("agent 1 (pid") && Catch::Matchers::Contains("runs --algo mcq, the coordinator --algo miq"));
  o = fleet("", "", " --id 1 --set decision.tie_break=highest_action", "");
  CHECK_THAT(o, Catch::Matchers::Contains("key decision.tie_break = highest_action there, lowest_action here"));
  // issue 21: an agent that learns with other parameters (these trained on unnoticed, exit 0).
  o = fleet("", "", " --id 1", " --set miq.p_start=0.2 --set miq.lambda_d=0.5");
  CHECK_THAT(o, Catch::Matchers::Contains("agent 2 (pid") &&
                    Catch::Matchers::Contains("runs another scenario: key miq.p_start = 0.2 there, 1 here") &&
                    Catch::Matchers::Contains("status 2"));
  // Deployment keys may differ between the processes of one fleet.
  o = fleet(" --set network.deadline=7", "", " --id 1 --set network.heartbeat_period=0.1", "");
  CHECK_THAT(o, Catch::Matchers::Contains("status 0"));
  // Two processes as agent 1: whichever joins second is refused and named, by the
  // coordinator before the run, or by itself when it sees the run fly the other one.
  o = fleet("", "", " --id 1", "", "--id 1");
  CHECK_THAT(o, Catch::Matchers::Contains("two processes claim agent 1"));
  // Refused within seconds, not after the discovery time-out.
  const auto pos = o.find("after ");
  REQUIRE(pos != std::string::npos);
  CHECK(std::stod(o.substr(pos + 6)) < 10.0);
}

TEST_CASE("every process of a refused fleet ends within 2 s with exit 2, not only the coordinator", "[dds][trust]") {
  // issue 22: on a refused mismatch or duplicate only the coordinator exited 2 at once; the
  // others exited 3 after network.discovery_timeout.
  const std::string bin = UAVCOV_BIN, file = test::paper_file(50);
  const std::string dir = "/tmp/uavcov-refused-" + std::to_string(::getpid());
  for (const std::string bad : {" --id 2 --set comm.radius=20", " --id 1"}) {  // a mismatch; a second agent 1
    INFO(bad);
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    const int d = domain_for(45);
    const std::string dd = " --domain " + std::to_string(d) + " --log-level off --insecure";
    auto role = [&](const std::string& name, const std::string& args) {
      return "(timeout 40 " + bin + " " + args + " --scenario " + file + dd + " >/dev/null 2>&1; echo \"$? $(date +%s.%N)\" > " +
             dir + "/" + name + ") & ";
    };
    const std::string cmd = role("world", "world") + role("a0", "agent --id 0") + role("a1", "agent --id 1") +
                            (bad == " --id 1" ? role("a2", "agent --id 2") : std::string()) + role("bad", "agent" + bad) +
                            "sleep 0.5; " + role("coordinator", "coordinator") + "wait";
    sh(cmd);
    auto ended = [&](const std::string& name) {
      std::ifstream in(dir + "/" + name);
      int status = -1;
      double at = 0;
      in >> status >> at;
      return std::make_pair(status, at);
    };
    const auto c = ended("coordinator");
    CHECK(c.first == 2);
    for (const std::string name : {"world", "a0", "a1", "bad"}) {
      INFO(name);
      const auto e = ended(name);
      CHECK(e.first == 2);
      CHECK(e.second - c.second < 2.0);
    }
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("a busy domain is refused: a second launch on it, a second coordinator on it", "[dds][trust]") {
  const std::string bin = UAVCOV_BIN, file = test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  const int d = domain_for(32);
  const Out o = sh("(timeout 60 " + bin + " launch " + file + " --train --train-episodes 200 --domain " + std::to_string(d) +
                   " > /dev/null 2>&1 & sleep 1; timeout 30 " + bin + " launch " + file + " --domain " + std::to_string(d) +
                   " 2>&1; echo \"status $?\"; wait)");
  CHECK_THAT(o.out, Catch::Matchers::Contains("--domain " + std::to_string(d) + ": another uavcov run on this host holds it") &&
                        Catch::Matchers::Contains("status 2"));
  // By hand, a second coordinator hears the first one's heartbeat.
  const int e = domain_for(33);
  const std::string dd = " --domain " + std::to_string(e) + " --log-level off --insecure";
  const Out c = sh("(timeout 20 " + bin + " coordinator --scenario " + file + dd + " & sleep 1; timeout 20 " + bin +
                   " coordinator --scenario " + file + dd + " 2>&1; echo \"status $?\"; pkill -f '" + dd + "'; wait) 2>/dev/null");
  CHECK_THAT(c.out, Catch::Matchers::Contains("already has a run: another coordinator") && Catch::Matchers::Contains("status 2"));
}
