// Runs the built `uavcov` binary: exit statuses, one-line errors, the JSON fields.
#include <catch2/catch.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <sys/wait.h>

#include "helpers.h"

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

TEST_CASE("uavcov episode --out writes the trajectory and coverage files", "[cli]") {
  const std::string dir = "/tmp/uavcov-cli-test-" + std::to_string(::getpid());
  const Run r = run("episode --out " + dir);
  REQUIRE(r.status == 0);
  FILE* f = std::fopen((dir + "/trajectory.csv").c_str(), "r");
  REQUIRE(f != nullptr);
  char line[256];
  REQUIRE(std::fgets(line, sizeof line, f) != nullptr);
  CHECK(std::string(line) == "tick,time,agent,x,y,target_row,target_col\n");
  std::fclose(f);
  f = std::fopen((dir + "/coverage.csv").c_str(), "r");
  REQUIRE(f != nullptr);
  std::fclose(f);
  std::system(("rm -rf " + dir).c_str());
}

TEST_CASE("bad input exits with status 2 and one line naming the problem", "[cli][bad-input]") {
  const std::string bad = "/tmp/uavcov-bad-" + std::to_string(::getpid()) + ".yaml";
  {
    FILE* f = std::fopen(bad.c_str(), "w");
    std::fputs("area:\n  width: 50\ncomm:\n  radius: -3\n", f);
    std::fclose(f);
  }
  struct Case {
    std::string args, message;
  } cases[] = {
      {"fly", "uavcov: error: unknown subcommand 'fly' (allowed: episode, eval, train, launch, world, agent, coordinator, keys, bench; see uavcov --help)\n"},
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
  };
  for (const auto& c : cases) {
    INFO(c.args);
    const Run r = run(c.args, true);
    CHECK(r.status == 2);
    CHECK(r.out == c.message);
  }
  std::remove(bad.c_str());
}
