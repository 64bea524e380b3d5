// Runs the built `uavcov` binary: exit statuses, one-line errors, the JSON fields.
#include <catch2/catch.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <sys/stat.h>
#include <sys/wait.h>

#include <fstream>

#include "helpers.h"
#include "uavcov/scenario.h"

namespace {
using Run = uavcov::test::Shell;

// The binary's stdout, or its stderr when `err` is asked.
Run run(const std::string& args, bool err = false) {
  return uavcov::test::shell(std::string(UAVCOV_BIN) + " " + args + (err ? " 2>&1 >/dev/null" : " 2>/dev/null"));
}

std::string paper50() { return uavcov::test::paper_file(50); }
}  // namespace

TEST_CASE("uavcov episode --json reports the paper scenario", "[cli]") {
  const Run r = run("episode --scenario " + paper50() + " --json");
  REQUIRE(r.status == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["grid"]["rows"] == 8);
  CHECK(j["grid"]["cols"] == 8);
  CHECK(j["T_min"].get<double>() == Approx(131.25));
  CHECK(j["covered"] == true);
  CHECK(j["T"].get<double>() >= 131.25);
  CHECK(j["agents"].size() == 3);
  CHECK(j["agents"][0]["start"].size() == 2);
  CHECK(j["agents"][0]["visited"].size() > 0);
  CHECK(j["trajectory_hash"].get<std::string>().size() == 16);
  CHECK(j.contains("ticks"));
  CHECK(j.contains("min_separation"));
  // The same command again: the same bits.
  const Run again = run("episode --scenario " + paper50() + " --json");
  CHECK(nlohmann::json::parse(again.out)["trajectory_hash"] == j["trajectory_hash"]);
  // --seed and --set change the run.
  const Run other = run("episode --scenario " + paper50() + " --json --seed 2 --set comm.radius=20");
  REQUIRE(other.status == 0);
  CHECK(nlohmann::json::parse(other.out)["trajectory_hash"] != j["trajectory_hash"]);
}

TEST_CASE("uavcov eval --json gives mean / variance and every run", "[cli]") {
  const Run r = run("eval --algo mcq --inits 5 --json --scenario " + paper50());
  REQUIRE(r.status == 0);
  const auto j = nlohmann::json::parse(r.out);
  REQUIRE(j["T"].size() == 5);
  double mean = 0, var = 0;
  for (const auto& t : j["T"]) mean += t.get<double>() / 5;
  for (const auto& t : j["T"]) var += (t.get<double>() - mean) * (t.get<double>() - mean) / 5;
  CHECK(j["T_mean"].get<double>() == Approx(mean));
  CHECK(j["T_var"].get<double>() == Approx(var));
  CHECK(j["covered_fraction"] == 1.0);
  CHECK(j["min_separation"].get<double>() > 0);
}

TEST_CASE("uavcov episode --out writes the trajectory and coverage files of that episode", "[cli]") {
  const std::string dir = "/tmp/uavcov-cli-test-" + std::to_string(::getpid());
  const Run r = run("episode --json --out " + dir);
  REQUIRE(r.status == 0);
  const auto j = nlohmann::json::parse(r.out);
  std::ifstream ej(dir + "/episode.json");
  CHECK(nlohmann::json::parse(ej) == j);
  CHECK(j["files"]["trajectory"] == dir + "/trajectory.csv");
  std::ifstream traj(dir + "/trajectory.csv");
  std::string line;
  REQUIRE(std::getline(traj, line));
  CHECK(line == "tick,time,agent,x,y,target_row,target_col");
  int rows = 0;
  std::string last;
  while (std::getline(traj, line)) {
    ++rows;
    last = line;
  }
  CHECK(rows == j["ticks"].get<int>() * 3);  // every tick, every agent
  CHECK(last.rfind(std::to_string(j["ticks"].get<int>() - 1) + ",", 0) == 0);
  // Each agent's first row is its start.
  std::ifstream again(dir + "/trajectory.csv");
  std::getline(again, line);
  std::getline(again, line);
  char x[64], y[64];
  REQUIRE(std::sscanf(line.c_str(), "0,0,0,%63[^,],%63[^,],", x, y) == 2);
  CHECK(std::stod(x) == j["agents"][0]["start"][0].get<double>());
  CHECK(std::stod(y) == j["agents"][0]["start"][1].get<double>());
  std::ifstream cov(dir + "/coverage.csv");
  REQUIRE(std::getline(cov, line));
  CHECK(line == "tick,time,covered_area_m2,covered_fraction");
  int crows = 0;
  double prev = 0, area = 0;
  while (std::getline(cov, line)) {
    ++crows;
    double t, tm, f;
    REQUIRE(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf", &t, &tm, &area, &f) == 4);
    REQUIRE(area >= prev);
    prev = area;
  }
  CHECK(crows == j["ticks"].get<int>());
  CHECK(area >= 0.98 * 2500);
  std::system(("rm -rf " + dir).c_str());
}

TEST_CASE("docs/cli.md is the output of uavcov --help-all", "[cli][docs]") {
  const std::string src = uavcov::test::source_dir();
  const uavcov::test::Shell o = uavcov::test::shell(std::string(UAVCOV_BIN) + " --help-all | sed '2s|^Usage: .*uavcov |Usage: uavcov |' | bash " +
                                                    src + "/tools/md-code.sh");
  REQUIRE(o.status == 0);
  std::ifstream in(src + "/docs/cli.md");
  const std::string doc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK(doc == o.out);  // regenerate with the command at the top of docs/cli.md
  CHECK(o.out.find("Usage: uavcov [OPTIONS] SUBCOMMAND") != std::string::npos);
}

TEST_CASE("uavcov keys lists every key with default and bounds, and docs/keys.md is its output", "[cli][docs]") {
  const Run md = run("keys --markdown");
  REQUIRE(md.status == 0);
  std::ifstream in(uavcov::test::source_dir() + "/docs/keys.md");
  const std::string doc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK(doc == md.out);  // regenerate with: build/uavcov keys --markdown > docs/keys.md
  const Run js = run("keys --json");
  REQUIRE(js.status == 0);
  const auto j = nlohmann::json::parse(js.out);
  const auto keys = uavcov::scenario_keys();
  REQUIRE(j["keys"].size() == keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) {
    CHECK(j["keys"][i]["key"] == keys[i].key);
    CHECK(j["keys"][i]["bounds"] == keys[i].bounds);
  }
  const Run plain = run("keys");
  CHECK(plain.out.find("motion.dt                    0.5") != std::string::npos);
  CHECK(plain.out.find("rules between keys:") != std::string::npos);
}

TEST_CASE("bad input exits with status 2 and one line naming the problem", "[cli][bad-input]") {
  const std::string bad = "/tmp/uavcov-bad-" + std::to_string(::getpid()) + ".yaml";
  const std::string dup = "/tmp/uavcov-dup-" + std::to_string(::getpid()) + ".yaml";
  const std::string fifo = "/tmp/uavcov-fifo-" + std::to_string(::getpid());
  {
    FILE* f = std::fopen(bad.c_str(), "w");
    std::fputs("area:\n  width: 50\ncomm:\n  radius: -3\n", f);
    std::fclose(f);
    f = std::fopen(dup.c_str(), "w");
    std::fputs("comm: {radius: 50, radius: 20}\n", f);
    std::fclose(f);
    ::mkfifo(fifo.c_str(), 0600);
  }
  struct Case {
    std::string args, message;
  } cases[] = {
      {"fly", "uavcov: error: unknown subcommand 'fly' (allowed: episode, eval, train, launch, world, agent, coordinator, record, view, replay, compare, keys, topics, batch, plot, security, bench; see uavcov --help)\n"},
      {"world --domain 5",
       "uavcov: error: security is on by default (security.enabled): give --set security.dir=DIR, the files of `uavcov "
       "security init DIR --agents 3` (one folder for the whole fleet), or --insecure to run without DDS Security, where "
       "anyone on the domain can join or forge samples (docs/security.md)\n"},
      {"world --domain 5 --set security.enabled=true --set security.dir=/nonexistent/sec",
       "uavcov: error: security.dir: '/nonexistent/sec' is not a folder (make it with: uavcov security init "
       "/nonexistent/sec --agents N)\n"},
      {"security init /tmp/x --agents 0",
       "uavcov: error: --agents: Value 0 not in range 1 to 1000 (see uavcov --help)\n"},
      {"episode --frobnicate", "uavcov: error: The following argument was not expected: --frobnicate (see uavcov --help)\n"},
      {"episode --set nope=1", "uavcov: error: --set nope=1: unknown key 'nope'\n"},
      {"episode --scenario " + bad,
       "uavcov: error: " + bad + ":4:11: key 'comm.radius': value -3 out of range (must be >= 0 and <= 1000000)\n"},
      {"episode --scenario /nonexistent.yaml",
       "uavcov: error: /nonexistent.yaml: cannot open scenario file: No such file or directory\n"},
      {"eval --set agents.count=0",
       "uavcov: error: --set agents.count=0: key 'agents.count': value 0 out of range (must be >= 1 and <= 1000)\n"},
      {"launch /nonexistent.yaml",
       "uavcov: error: /nonexistent.yaml: cannot open scenario file: No such file or directory\n"},
      {"agent --id 7 --domain 3",
       "uavcov: error: --id: agent 7 does not exist (agents.count = 3)\n"},
      {"episode --set agents.initial_positions=[[1,1],[2,2],[80,3]]",
       "uavcov: error: --set agents.initial_positions=[[1,1],[2,2],[80,3]]: key 'agents.initial_positions[2]': "
       "value [80, 3] outside the area [0, 50] x [0, 50]\n"},
      {"episode --scenario /tmp", "uavcov: error: /tmp: cannot read scenario file: it is a directory\n"},
      {"episode --scenario " + fifo, "uavcov: error: " + fifo + ": cannot read scenario file: it is a FIFO\n"},
      {"episode --scenario /dev/zero", "uavcov: error: /dev/zero: cannot read scenario file: it is a character device\n"},
      {"episode --scenario /proc/self/mem", "uavcov: error: /proc/self/mem: cannot read scenario file: Input/output error\n"},
      {"episode --scenario " + dup, "uavcov: error: " + dup + ":1:20: key 'comm.radius' given twice (first at " + dup + ":1:16)\n"},
      {"episode --seed -1",
       "uavcov: error: --seed: '-1' is not a decimal count (0, 1, 2, ...; no sign, no leading zero) (see uavcov --help)\n"},
      {"episode --init -1",
       "uavcov: error: --init: '-1' is not a decimal count (0, 1, 2, ...; no sign, no leading zero) (see uavcov --help)\n"},
      {"train --seed 010",
       "uavcov: error: --seed: '010' is not a decimal count (0, 1, 2, ...; no sign, no leading zero) (see uavcov --help)\n"},
      {"launch --train --train-episodes 0",
       "uavcov: error: --train-episodes: Value 0 not in range 1 to 1000000000 (see uavcov --help)\n"},
      {"launch --train --train-episodes -5",
       "uavcov: error: --train-episodes: Value -5 not in range 1 to 1000000000 (see uavcov --help)\n"},
      {"train --load /tmp", "uavcov: error: /tmp/training.json: cannot open checkpoint file: No such file or directory (no checkpoint here)\n"},
      {"train --resume " + bad, "uavcov: error: " + bad + "/training.json: cannot open checkpoint file: Not a directory (no checkpoint here)\n"},
      {"launch --out " + bad, "uavcov: error: --out " + bad + ": cannot create folder: Not a directory\n"},
      {"train --save " + bad + "/x", "uavcov: error: --save " + bad + "/x: cannot create folder: Not a directory\n"},
  };
  for (const auto& c : cases) {
    INFO(c.args);
    const Run r = run(c.args, true);
    CHECK(r.status == 2);
    CHECK(r.out == c.message);
  }
  std::remove(bad.c_str());
  std::remove(dup.c_str());
  std::remove(fifo.c_str());
}

TEST_CASE("launch refuses up front a fleet larger than one host's ports of a domain hold, naming the figure and the way out",
          "[cli][bad-input]") {
  const std::string bin = UAVCOV_BIN;
  const uavcov::test::Shell o =
      uavcov::test::shell(bin + " launch --set agents.count=119 --set area.width=330 --set area.height=330 2>&1");
  CHECK(o.status == 2);
  CHECK(o.out.find("one host's ports of a DDS domain hold 118 agents besides the world and the coordinator") != std::string::npos);
  CHECK(o.out.find("spread the roles over several hosts") != std::string::npos);
  // A server of one's own does not lift it: the ports are the same.
  const uavcov::test::Shell own = uavcov::test::shell(bin + " launch --set agents.count=119 --set area.width=330 --set "
                                                            "area.height=330 --set network.discovery_server=127.0.0.1:1 2>&1");
  CHECK(own.status == 2);
  CHECK(own.out.find("hold 118 agents") != std::string::npos);
}

TEST_CASE("launch refuses up front an MC-Q fleet larger than one host's discovery matched, naming the figure and the way out",
          "[cli][bad-input]") {
  // MC-Q's ξ exchange gives each agent a query and an answer writer to every other agent:
  // 55 and 60 MC-Q agents never all matched on one host (docs/architecture.md). Refused
  // before any process starts (a start would wait out discovery_timeout and fail).
  const std::string bin = UAVCOV_BIN;
  const uavcov::test::Shell o = uavcov::test::shell(
      "timeout 20 " + bin + " launch --algo mcq --train --set agents.count=51 --set area.width=220 --set area.height=220 2>&1");
  CHECK(o.status == 2);
  CHECK(o.out.find("agents.count = 51 with --algo mcq") != std::string::npos);
  CHECK(o.out.find("at most 50 MC-Q agents on one host") != std::string::npos);
  CHECK(o.out.find("--algo miq") != std::string::npos);
  // Refused before anything starts: no discovery server, no process.
  CHECK(o.out.find("discovery server") == std::string::npos);
  CHECK(o.out.find("processes started") == std::string::npos);
  // Only MC-Q: the same fleet with MI-Q is not refused for it (checked without starting it: a
  // bad --out folder is the first thing refused after the fleet's size).
  const uavcov::test::Shell miq = uavcov::test::shell("timeout 20 " + bin + " launch --algo miq --set agents.count=51 --set "
                                                            "area.width=220 --set area.height=220 --out /proc/no-such-dir 2>&1");
  CHECK(miq.status == 2);
  CHECK(miq.out.find("agents.count = 51") == std::string::npos);
  CHECK(miq.out.find("--out") != std::string::npos);
}

TEST_CASE("every result records how it was made: build, transport, security, overrides, the scenario file's hash",
          "[cli]") {
  const Run sum = uavcov::test::shell("sha256sum " + paper50());
  REQUIRE(sum.status == 0);
  for (const std::string cmd : {"episode", "eval --inits 2", "train --episodes 3"}) {
    INFO(cmd);
    const Run r = run(cmd + " --scenario " + paper50() + " --set comm.radius=40 --seed 9 --json");
    REQUIRE(r.status == 0);
    const auto m = nlohmann::json::parse(r.out)["made"];
    CHECK(m["transport"] == "in-process");
    CHECK(m["security"] == "in-process");
    CHECK(m["overrides"] == nlohmann::json::array({"comm.radius=40", "seed=9"}));
    CHECK(m["scenario_file"] == paper50());
    CHECK(m["scenario_file_hash"] == "sha256:" + sum.out.substr(0, 64));
    CHECK_THAT(m["build"].get<std::string>(), Catch::Matchers::StartsWith("uavcov "));
  }
  const auto d = nlohmann::json::parse(run("episode --json").out)["made"];  // the built-in defaults: no file
  CHECK(d["scenario_file"].is_null());
  CHECK(d["scenario_file_hash"].is_null());
}

TEST_CASE("the project stands on its own: no tracked file points outside the repository", "[cli][docs]") {
  // The thesis' readings and the Fast DDS facts are the project's own docs/readings.md and
  // docs/dds-notes.md; a clone of the project alone has nothing beside it.
  const uavcov::test::Shell o = uavcov::test::shell(
      "cd " + uavcov::test::source_dir() + " && git rev-parse --is-inside-work-tree >/dev/null 2>&1 && "
      // (the patterns in two pieces each, so that this file does not name them itself)
      "git grep -n -e '\\.\\./shar''ed' -e 'READ''ING\\.md' -e 'DDS-''NOTES' -- . ':!.ci' || true");
  INFO(o.out);
  CHECK(o.out.empty());
}

TEST_CASE("uavcov topics lists the topic table, and docs/topics.md is its output", "[cli][docs]") {
  const Run md = run("topics --markdown");
  REQUIRE(md.status == 0);
  std::ifstream in(uavcov::test::source_dir() + "/docs/topics.md");
  const std::string doc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK(doc == md.out);  // regenerate with: build/uavcov topics --markdown > docs/topics.md
  const auto j = nlohmann::json::parse(run("topics --json").out);
  CHECK(j["topics"].size() == 16);
  CHECK(j["topics"][1]["name"] == "uavcov_decision_request_<agent>");
  CHECK(j["topics"][1]["writers"] == "world");
}

TEST_CASE("train --save stopped by SIGTERM leaves no temporary file, and its checkpoint whole", "[cli]") {
  // issue 22: SIGTERM during train --save left .tmp.PID table files in 3 of 6 tries.
  const std::string dir = "/tmp/uavcov-term-save-" + std::to_string(::getpid());
  for (int k = 0; k < 6; ++k) {
    INFO("try " << k);
    std::system(("rm -rf " + dir).c_str());
    const Run r = uavcov::test::shell(
        "(" + std::string(UAVCOV_BIN) + " train --scenario " + uavcov::test::source_dir() +
        "/scenarios/paper/fixed-start.yaml --episodes 100000 --set training.stop_unchanged=0 --set "
        "training.checkpoint_every=1 --save " + dir + " >/dev/null 2>&1 & P=$!; sleep 0." + std::to_string(3 + k) +
        "; kill -TERM $P; wait $P; echo $?)");
    CHECK(r.out == "143\n");
    const Run tmp = uavcov::test::shell("ls " + dir + " | grep -c '\\.tmp\\.' || true");
    CHECK(tmp.out == "0\n");
    // What is there is a checkpoint that train --resume takes, or nothing yet.
    const Run resume = uavcov::test::shell("test ! -e " + dir + "/training.json || " + std::string(UAVCOV_BIN) +
                                           " train --scenario " + uavcov::test::source_dir() +
                                           "/scenarios/paper/fixed-start.yaml --episodes 1 --resume " + dir +
                                           " >/dev/null 2>&1; echo $?");
    CHECK(resume.out == "0\n");
  }
  std::system(("rm -rf " + dir).c_str());
}

