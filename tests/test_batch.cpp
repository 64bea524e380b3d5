// Scenario batches through the CLI: expansion, bad batch files, resume after a kill, the
// summary recomputed from the rows, shards merged equal to one run.
#include <catch2/catch.hpp>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "helpers.h"

namespace {
using nlohmann::json;
using Catch::Matchers::Contains;
using Out = uavcov::test::Shell;
Out sh(const std::string& c) { return uavcov::test::shell(c); }
const std::string bin = UAVCOV_BIN;

std::string tmp(const std::string& tag) { return "/tmp/uavcov-test-batch-" + tag + "-" + std::to_string(::getpid()); }

std::string write(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

std::vector<json> rows(const std::string& dir) {
  std::vector<json> v;
  std::ifstream in(dir + "/runs.jsonl");
  for (std::string l; std::getline(in, l);)
    if (!l.empty()) v.push_back(json::parse(l));
  return v;
}

// A row without what differs between two runs of one job (its wall time).
std::map<std::string, json> by_run(const std::vector<json>& rs) {
  std::map<std::string, json> m;
  for (json r : rs) {
    r.erase("wall_s");
    r.erase("check");  // of the whole row, wall_s included
    const std::string k = r["job"].get<std::string>() + "/" + std::to_string(r["init"].get<int>());
    REQUIRE(m.count(k) == 0);  // every run exactly once
    m[k] = r;
  }
  return m;
}

std::string base() { return uavcov::test::source_dir() + "/scenarios/paper/rc50.yaml"; }
}  // namespace

TEST_CASE("a batch expands its grid, zips, algorithms and seeds into one job each", "[batch]") {
  const std::string dir = tmp("expand");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string f = write(dir + "/b.yaml", "base: " + base() +
                                                   "\nalgos: [mcq, miq]\nseeds: [1, 2]\ninits: 2\n"
                                                   "grid:\n  comm.radius: [10, 20, 30]\n  decision.tie_break: [lowest_action, highest_action]\n"
                                                   "zip:\n  area.width: [50, 60]\n  area.height: [50, 60]\n");
  const Out o = sh(bin + " batch " + f + " --out " + dir + "/out 2>&1");
  INFO(o.out);
  REQUIRE(o.status == 0);
  const json m = json::parse(std::ifstream(dir + "/out/batch.json"));
  REQUIRE(m["jobs"].size() == 2u * 3 * 2 * 2 * 2);  // zip rows x grid x algos x seeds
  std::set<std::string> keys;
  for (const auto& j : m["jobs"]) keys.insert(j["key"].get<std::string>());
  CHECK(keys.size() == m["jobs"].size());
  CHECK(keys.count("algo=mcq|area.width=60|area.height=60|comm.radius=20|decision.tie_break=highest_action|seed=2") == 1);
  const auto rs = rows(dir + "/out");
  CHECK(rs.size() == 2 * m["jobs"].size());  // two initial conditions each
  // A row carries its overrides and the run's T; the same run through `eval` agrees.
  for (const auto& r : rs)
    if (r["algo"] == "miq" && r["overrides"]["comm.radius"] == "30" && r["overrides"]["area.width"] == "60" &&
        r["overrides"]["decision.tie_break"] == "lowest_action" && r["seed"] == 2 && r["init"] == 1) {
      const Out e = sh(bin + " eval --algo miq --inits 2 --scenario " + base() +
                       " --set area.width=60 --set area.height=60 --set comm.radius=30 --seed 2 --json");
      CHECK(json::parse(e.out)["runs"][1]["T"] == r["T"]);
    }
  std::filesystem::remove_all(dir);
}

TEST_CASE("a bad batch file is refused before anything runs, naming the file, line and key", "[batch]") {
  const std::string dir = tmp("bad");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  auto refuse = [&](const std::string& text) {
    const std::string f = write(dir + "/b.yaml", text);
    const Out o = sh(bin + " batch " + f + " --out " + dir + "/out 2>&1; echo status $?");
    CHECK_FALSE(std::filesystem::exists(dir + "/out/runs.jsonl"));
    return o.out;
  };

  CHECK_THAT(refuse("base: " + base() + "\nsweep: {comm.radius: [1]}\n"),
             Contains("b.yaml:2:1: key 'sweep': unknown key") && Contains("status 2"));
  CHECK_THAT(refuse("base: " + base() + "\ngrid:\n  comm.radius: [10, -5]\n"),
             Contains("b.yaml:3:3: grid.comm.radius: --set comm.radius=-5: key 'comm.radius': value -5 out of range") &&
                 Contains("status 2"));
  CHECK_THAT(refuse("base: " + base() + "\ngrid:\n  comm.radiu: [10]\n"), Contains("unknown key 'comm.radiu'") && Contains("status 2"));
  CHECK_THAT(refuse("base: " + base() + "\nzip:\n  area.width: [50, 60]\n  area.height: [50]\n"),
             Contains("key 'zip.area.height': 1 values, but zip.area.width has 2"));
  CHECK_THAT(refuse("base: " + base() + "\nmode: sometimes\n"), Contains("key 'mode': 'sometimes' (allowed: episodes, train, curve, trajectory)"));
  CHECK_THAT(refuse("parts:\n  a: {base: " + base() + ", grid: {comm.radius: [10]}, mode: never}\n"),
             Contains("b.yaml:2:") && Contains(": key 'parts.a.mode': 'never'"));
  CHECK_THAT(refuse("parts:\n  a: {base: " + base() + ", sweep: 1}\n"), Contains("key 'parts.a.sweep': unknown key"));
  CHECK_THAT(refuse("base: " + base() + "\ngrid: {comm.radius: [10]}\nwhen:\n  - {if: {comm.radiu: 10}, set: {reward.c1_T: 1.6}}\n"),
             Contains("key 'when.if.comm.radiu': not algo, seed or a key of grid or zip"));
  CHECK_THAT(refuse("base: " + base() + "\ngrid: {comm.radius: [10]}\nwhen:\n  - {if: {comm.radius: 10}, set: {reward.c1_T: -1}}\n"),
             Contains("b.yaml:4:35: when.set.reward.c1_T: ") && Contains("status 2"));
  CHECK_THAT(refuse("base: " + base() + "\nseeds: [1, 07]\n"), Contains("'07' is not a decimal seed"));
  CHECK_THAT(refuse("mode: episodes\n"), Contains("key 'base': the base scenario file is required"));
  CHECK_THAT(refuse("base: " + base() + "\nalgos: [miq, qlearn]\n"), Contains("key 'algos': 'qlearn' (allowed: mcq, miq, sweep, route)"));
  CHECK_THAT(refuse("base: " + base() + "\nmode: train\nalgos: [sweep]\n"),
             Contains("key 'algos': sweep is a planner that does not learn: mode train trains (sweep runs in modes episodes and trajectory)"));
  CHECK_THAT(refuse("base: " + base() + "\nmode: curve\nalgos: [miq, sweep]\n"),
             Contains("key 'algos': sweep is a planner that does not learn: mode curve trains"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a batch killed midway and run again completes every run exactly once, as one run would", "[batch]") {
  const std::string dir = tmp("resume");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  // MI-Q training jobs of a few hundred milliseconds each, one worker.
  const std::string f = write(dir + "/b.yaml", "base: " + uavcov::test::source_dir() +
                                                   "/scenarios/paper/fixed-start.yaml\nmode: train\nepisodes: 400\n"
                                                   "grid:\n  comm.radius: [20, 30, 40, 50, 60]\n  miq.p_stop: [0.05, 0.1]\n");
  REQUIRE(sh(bin + " batch " + f + " --jobs 1 --out " + dir + "/once 2>/dev/null").status == 0);
  const auto once = by_run(rows(dir + "/once"));
  REQUIRE(once.size() == 10);
  // Kill -9 as soon as some rows are in; then a torn row, as a kill during a write would leave.
  sh("(" + bin + " batch " + f + " --jobs 1 --out " + dir + "/cut 2>/dev/null & P=$!; "
     "while [ $(cat " + dir + "/cut/runs.jsonl 2>/dev/null | wc -l) -lt 3 ]; do sleep 0.02; done; kill -9 $P; wait) ");
  const auto partial = rows(dir + "/cut");
  CHECK(partial.size() >= 3);
  CHECK(partial.size() < 10);
  sh("printf '{\"job\":\"" + partial.front()["job"].get<std::string>() + "\",\"T\":1' >> " + dir + "/cut/runs.jsonl");
  const Out again = sh(bin + " batch " + f + " --jobs 1 --out " + dir + "/cut 2>&1");
  INFO(again.out);
  REQUIRE(again.status == 0);
  CHECK_THAT(again.out, Catch::Matchers::Contains("dropped the rows of runs cut off by a kill"));
  const auto resumed = by_run(rows(dir + "/cut"));
  CHECK(resumed == once);
  std::filesystem::remove_all(dir);
}

TEST_CASE("the batch summary is the rows' n, mean, s² and 95 % interval per grid cell", "[batch]") {
  const std::string dir = tmp("summary");
  std::filesystem::remove_all(dir);
  REQUIRE(sh(bin + " batch " + uavcov::test::source_dir() + "/scenarios/batches/smoke.yaml --out " + dir + " 2>/dev/null").status == 0);
  std::map<std::string, std::vector<double>> T;
  for (const auto& r : rows(dir)) T[r["algo"].get<std::string>() + "," + r["overrides"]["comm.radius"].get<std::string>()].push_back(r["T"]);
  std::ifstream in(dir + "/summary.csv");
  std::string line;
  std::getline(in, line);
  CHECK(line == "algo,comm.radius,n,T_mean,T_var,ci95_low,ci95_high,covered_fraction,min_separation,near_miss_ticks");
  int cells = 0;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<std::string> c;
    for (std::string x; std::getline(ss, x, ',');) c.push_back(x);
    REQUIRE(c.size() >= 7);
    const auto& t = T[c[0] + "," + c[1]];
    double mean = 0, var = 0;
    for (double x : t) mean += x / static_cast<double>(t.size());
    for (double x : t) var += (x - mean) * (x - mean) / static_cast<double>(t.size());  // (6.3)
    CHECK(std::stoul(c[2]) == t.size());
    CHECK(std::stod(c[3]) == Approx(mean).epsilon(1e-12));
    CHECK(std::stod(c[4]) == Approx(var).epsilon(1e-12));
    CHECK(std::stod(c[5]) == Approx(mean - 1.96 * std::sqrt(var / static_cast<double>(t.size()))).epsilon(1e-12));
    ++cells;
  }
  CHECK(cells == 6);
  std::filesystem::remove_all(dir);
}

TEST_CASE("shards of a batch merge into the rows of one run, and a missing or doubled shard is named", "[batch]") {
  const std::string dir = tmp("shard");
  std::filesystem::remove_all(dir);
  const std::string f = uavcov::test::source_dir() + "/scenarios/batches/smoke.yaml";
  REQUIRE(sh(bin + " batch " + f + " --out " + dir + "/all 2>/dev/null").status == 0);
  REQUIRE(sh(bin + " batch " + f + " --shard 1/2 --out " + dir + "/s1 2>/dev/null").status == 0);
  REQUIRE(sh(bin + " batch " + f + " --shard 2/2 --out " + dir + "/s2 2>/dev/null").status == 0);
  const auto s1 = rows(dir + "/s1"), s2 = rows(dir + "/s2");
  CHECK_FALSE(s1.empty());
  CHECK_FALSE(s2.empty());
  REQUIRE(sh(bin + " batch merge " + dir + "/s1 " + dir + "/s2 --out " + dir + "/merged 2>/dev/null").status == 0);
  CHECK(by_run(rows(dir + "/merged")) == by_run(rows(dir + "/all")));
  CHECK(sh("cat " + dir + "/merged/summary.csv").out == sh("cat " + dir + "/all/summary.csv").out);
  const Out missing = sh(bin + " batch merge " + dir + "/s1 --out " + dir + "/m2 2>&1; echo status $?");
  CHECK_THAT(missing.out, Catch::Matchers::Contains("do not hold every run exactly once") &&
                              Catch::Matchers::Contains("is missing") && Catch::Matchers::Contains("status 2"));
  const Out twice = sh(bin + " batch merge " + dir + "/s1 " + dir + "/s2 " + dir + "/all --out " + dir + "/m3 2>&1; echo status $?");
  CHECK_THAT(twice.out, Catch::Matchers::Contains("is in both") && Catch::Matchers::Contains("status 2"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("batch merge refuses what a shard folder may hold but a batch never writes: links, a foreign batch file, "
          "edited rows",
          "[batch][bad-input]") {
  // issue 22: merge followed a link in a shard's files/ (to /etc), echoed the first line of a
  // file a shard's batch.json names (/etc/shadow's), and took an edited row (T = -1e308).
  const std::string dir = tmp("hostile");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string fixed = uavcov::test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  const std::string f = write(dir + "/b.yaml", "base: " + fixed + "\nmode: trajectory\nalgos: [sweep]\n");
  REQUIRE(sh(bin + " batch " + f + " --out " + dir + "/s 2>/dev/null").status == 0);
  auto fresh = [&](const std::string& name) {
    sh("rm -rf " + dir + "/" + name + " && cp -a " + dir + "/s " + dir + "/" + name);
    return dir + "/" + name;
  };
  SECTION("a link among a job's files") {
    const std::string s = fresh("link");
    const Out files = sh("ls -d " + s + "/files/*/* | head -1");
    REQUIRE_FALSE(files.out.empty());
    const std::string job_dir = files.out.substr(0, files.out.find('\n'));
    REQUIRE(sh("ln -s /etc " + job_dir + "/etc").status == 0);
    const Out o = sh(bin + " batch merge " + s + " --out " + dir + "/m1 2>&1; echo status $?");
    CHECK_THAT(o.out, Contains("a symbolic link") && Contains("/etc") && Contains("status 2"));
    CHECK_FALSE(std::filesystem::exists(dir + "/m1/files"));  // nothing half-copied
    CHECK_FALSE(std::filesystem::exists(dir + "/m1/runs.jsonl"));
  }
  SECTION("a batch.json naming another file as its batch") {
    const std::string s = fresh("foreign");
    write(dir + "/secret.txt", "root:SECRET-FIRST-LINE:19000:0:99999:7:::\n");
    json m = json::parse(sh("cat " + s + "/batch.json").out);
    m["batch"] = dir + "/secret.txt";
    write(s + "/batch.json", m.dump());
    const Out o = sh(bin + " batch merge " + s + " --out " + dir + "/m2 2>&1; echo status $?");
    CHECK_THAT(o.out, Contains("status 2") && Contains("secret.txt"));
    CHECK(o.out.find("SECRET-FIRST-LINE") == std::string::npos);
  }
  SECTION("an edited row") {
    const std::string s = fresh("edited");
    std::string rows_text = sh("cat " + s + "/runs.jsonl").out;
    const auto at = rows_text.find("\"T\":");
    REQUIRE(at != std::string::npos);
    const auto end = rows_text.find_first_of(",}", at);
    rows_text.replace(at, end - at, "\"T\":-1e308");
    write(s + "/runs.jsonl", rows_text);
    const Out o = sh(bin + " batch merge " + s + " --out " + dir + "/m3 2>&1; echo status $?");
    CHECK_THAT(o.out, Contains("runs.jsonl") && Contains("does not match its check") && Contains("status 2"));
    CHECK_FALSE(std::filesystem::exists(dir + "/m3/summary.csv"));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("uavcov plot draws T and s² against the swept key as PNG and SVG images", "[batch][plot]") {
  const std::string dir = tmp("plot");
  std::filesystem::remove_all(dir);
  REQUIRE(sh(bin + " batch " + uavcov::test::source_dir() + "/scenarios/batches/smoke.yaml --out " + dir + " 2>/dev/null").status == 0);
  const Out o = sh(bin + " plot " + dir + " 2>&1");
  INFO(o.out);
  REQUIRE(o.status == 0);
  for (const char* name : {"T_vs_comm_radius", "var_vs_comm_radius"}) {
    INFO(name);
    const std::string png = dir + "/figures/" + name + ".png";
    std::ifstream in(png, std::ios::binary);
    unsigned char h[24] = {};
    in.read(reinterpret_cast<char*>(h), sizeof h);
    REQUIRE(in.gcount() == 24);
    CHECK(std::string(reinterpret_cast<char*>(h + 1), 3) == "PNG");
    const unsigned w = (h[16] << 24) | (h[17] << 16) | (h[18] << 8) | h[19];
    const unsigned ht = (h[20] << 24) | (h[21] << 16) | (h[22] << 8) | h[23];
    CHECK(w > 600);  // 7 x 4.5 inches at 110 dpi, trimmed to the drawing
    CHECK(w < 900);
    CHECK(ht > 400);
    CHECK(ht < 600);
    CHECK(std::filesystem::file_size(png) > 10000);
    const Out svg = sh("head -c 400 " + dir + "/figures/" + name + ".svg");
    CHECK_THAT(svg.out, Catch::Matchers::Contains("<svg"));
  }
  const Out bad = sh(bin + " plot /nonexistent 2>&1; echo status $?");
  CHECK_THAT(bad.out, Catch::Matchers::Contains("not a batch's results") && Catch::Matchers::Contains("status 2"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a batch of parts runs each part its own way, applies when-rules to their grid points only, and plots trajectories (the sweep baseline's too)", "[batch][plot]") {
  const std::string dir = tmp("parts");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string fixed = uavcov::test::source_dir() + "/scenarios/paper/fixed-start.yaml";
  const std::string f = write(dir + "/b.yaml", "parts:\n"
                                                   "  paths: {base: " + fixed + ", mode: trajectory, algos: [miq, sweep], episodes: 30}\n"
                                                   "  sweep:\n    base: " + base() + "\n    algos: [mcq, miq]\n    inits: 3\n"
                                                   "    grid: {comm.radius: [10, 50]}\n"
                                                   "    when:\n      - {if: {algo: miq, comm.radius: 10}, set: {motion.v_max: 2.5}}\n");
  const Out o = sh(bin + " batch " + f + " --out " + dir + "/out 2>&1");
  INFO(o.out);
  REQUIRE(o.status == 0);
  const auto rs = rows(dir + "/out");
  REQUIRE(rs.size() == 2 + 4 * 3);
  int adjusted = 0, planned = 0;
  for (const auto& r : rs) {
    if (r["part"] == "paths" && r["algo"] == "sweep") {  // a planner: its one episode, as `uavcov episode` runs it
      ++planned;
      CHECK(r["mode"] == "trajectory");
      const json e = json::parse(sh(bin + " episode --algo sweep --scenario " + fixed + " --json").out);
      CHECK(r["T"] == e["T"]);
      CHECK(r["covered"] == e["covered"]);
      CHECK(r["min_separation"] == e["min_separation"]);
      CHECK(r["T_untrained"].is_null());
      const json ep = json::parse(std::ifstream(dir + "/out/" + r["files"].get<std::string>() + "/planned/episode.json"));
      CHECK(ep["trajectory_hash"] == e["trajectory_hash"]);
      CHECK_FALSE(std::filesystem::exists(dir + "/out/" + r["files"].get<std::string>() + "/trained"));
      continue;
    }
    if (r["part"] == "paths") {
      CHECK(r["mode"] == "trajectory");
      // The same training by hand: the row's T and the trained episode's files agree with it.
      const Out t = sh(bin + " train --algo miq --episodes 30 --scenario " + fixed + " --json");
      const json tj = json::parse(t.out);
      CHECK(r["T"] == tj["T_final"]);
      CHECK(r["T_untrained"] == tj["T_untrained"]);
      CHECK(r["T_best"] == tj["T_best"]);
      const json ep = json::parse(std::ifstream(dir + "/out/" + r["files"].get<std::string>() + "/trained/episode.json"));
      CHECK(ep["T"] == r["T"]);
      CHECK(r["area"] == json::array({50.0, 50.0}));
      continue;
    }
    CHECK(r["part"] == "sweep");
    const bool rule = r["algo"] == "miq" && r["overrides"]["comm.radius"] == "10";
    CHECK(r.contains("adjusted") == rule);
    if (!rule) continue;
    ++adjusted;
    CHECK(r["adjusted"] == json({{"motion.v_max", "2.5"}}));
    const Out e = sh(bin + " eval --algo miq --inits 3 --scenario " + base() + " --set comm.radius=10 --set motion.v_max=2.5 --json");
    CHECK(json::parse(e.out)["runs"][r["init"].get<int>()]["T"] == r["T"]);
  }
  CHECK(adjusted == 3);
  CHECK(planned == 1);
  // The summary: one cell per part, algorithm and grid point; the adjusted cell says what was changed.
  const json summary = json::parse(std::ifstream(dir + "/out/summary.json"));
  CHECK(summary.size() == 2 + 4);
  const Out md = sh("cat " + dir + "/out/summary.md");
  CHECK_THAT(md.out, Catch::Matchers::Contains("| sweep | miq (motion.v_max=2.5) | 10 |"));
  // Figures 6.1 and 6.2 from the trajectory part; the sweep from the other.
  const Out p = sh(bin + " plot " + dir + "/out 2>&1");
  INFO(p.out);
  REQUIRE(p.status == 0);
  for (const char* name : {"trajectories", "coverage", "T_vs_comm_radius"}) {
    INFO(name);
    std::ifstream in(dir + "/out/figures/" + name + ".png", std::ios::binary);
    char h[8] = {};
    in.read(h, sizeof h);
    CHECK(std::string(h + 1, 3) == "PNG");
    CHECK(std::filesystem::file_size(dir + "/out/figures/" + name + ".png") > 10000);
  }
  // Shards of a batch with files merge them too.
  REQUIRE(sh(bin + " batch " + f + " --shard 1/2 --out " + dir + "/s1 2>/dev/null").status == 0);
  REQUIRE(sh(bin + " batch " + f + " --shard 2/2 --out " + dir + "/s2 2>/dev/null").status == 0);
  REQUIRE(sh(bin + " batch merge " + dir + "/s1 " + dir + "/s2 --out " + dir + "/merged 2>/dev/null").status == 0);
  CHECK(by_run(rows(dir + "/merged")) == by_run(rs));
  for (const auto& r : rs)
    if (r["part"] == "paths")
      CHECK(std::filesystem::exists(dir + "/merged/" + r["files"].get<std::string>() +
                                    (r["algo"] == "sweep" ? "/planned" : "/trained") + "/trajectory.csv"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("every shipped batch file loads", "[batch]") {
  for (const auto& e : std::filesystem::directory_iterator(uavcov::test::source_dir() + "/scenarios/batches")) {
    INFO(e.path());
    const std::string dir = tmp("ship");
    std::filesystem::remove_all(dir);
    // A shard that holds no job: the file is read and every job's scenario loaded, nothing runs.
    const Out o = sh(bin + " batch " + e.path().string() + " --shard 1/100000 --out " + dir + " 2>&1");
    CHECK(o.status == 0);
    CHECK_THAT(o.out, Catch::Matchers::Contains(" jobs in shard 1/100000"));
    std::filesystem::remove_all(dir);
  }
}

TEST_CASE("a batch keeps every worker busy: short jobs run beside a long one instead of after it", "[batch]") {
  // Two workers; the jobs in file order: a short one, a long training, three short ones. A
  // batch that waited on the long job's output once the first short one ended (as one did:
  // its poll results fell out of step with its jobs when a job ended) ran the other short
  // jobs only after the long one, so its row came second.
  const std::string dir = tmp("busy");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string f = write(dir + "/b.yaml", "parts:\n"
                                                   "  first: {base: " + base() + ", mode: episodes}\n"
                                                   "  long: {base: " + base() + ", mode: episodes, inits: 2000,\n"
                                                   "         set: {agents.count: 10, area.width: 100, area.height: 100}}\n"
                                                   "  short: {base: " + base() + ", mode: episodes, grid: {comm.radius: [10, 20, 30]}}\n");
  const Out o = sh(bin + " batch " + f + " --jobs 2 --out " + dir + "/out 2>&1");
  INFO(o.out);
  REQUIRE(o.status == 0);
  // The parts in the order their rows were written (the long job's 2,000 rows at once).
  const Out order = sh("grep -o '\"part\":\"[a-z]*\"' " + dir + "/out/runs.jsonl | uniq -c | awk '{print $1, $2}'");
  CHECK(order.out == "1 \"part\":\"first\"\n3 \"part\":\"short\"\n2000 \"part\":\"long\"\n");
  std::filesystem::remove_all(dir);
}

TEST_CASE("uavcov plot draws an episode folder, and --animate flies it again as a GIF", "[batch][plot]") {
  const std::string bin = UAVCOV_BIN;
  const std::string dir = "/tmp/uavcov-test-animate-" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  REQUIRE(sh(bin + " episode --out " + dir + " > /dev/null").status == 0);
  const Out o = sh(bin + " plot " + dir + " --animate 2>&1");
  INFO(o.out);
  REQUIRE(o.status == 0);
  for (const char* f : {"/episode.png", "/episode.gif"}) {
    INFO(f);
    CHECK(std::filesystem::file_size(dir + f) > 20000);
  }
  std::ifstream in(dir + "/episode.gif", std::ios::binary);
  std::string gif((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK(gif.substr(0, 6) == "GIF89a");
  // One image descriptor (0x2C after a graphic control block) per frame: tens of frames.
  std::size_t frames = 0;
  for (std::size_t at = gif.find("\x21\xF9\x04"); at != std::string::npos; at = gif.find("\x21\xF9\x04", at + 3)) ++frames;
  CHECK(frames >= 30);
  CHECK(frames <= 91);
  // A folder of no episodes (a batch's results) has nothing to fly again.
  std::filesystem::create_directories(dir + "/batch");
  const Out bad = sh(bin + " plot " + dir + "/batch --animate 2>&1");
  CHECK(bad.status == 2);
  CHECK_THAT(bad.out, Catch::Matchers::Contains("animations are of episodes"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a curve batch's rows carry T_min, and uavcov plot draws one convergence panel per swept value", "[batch][plot]") {
  const std::string bin = UAVCOV_BIN;
  const std::string dir = "/tmp/uavcov-test-convergence-" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string f = dir + "/curve.yaml";
  std::ofstream(f) << "base: " << base() << "\nmode: curve\nalgos: [mcq, miq]\nset:\n  mcq.episodes: 40\n  miq.episodes: 40\n"
                   << "grid:\n  comm.radius: [20, 60]\n";
  const Out b = sh(bin + " batch " + f + " --out " + dir + "/out 2>&1");
  INFO(b.out);
  REQUIRE(b.status == 0);
  const auto rs = rows(dir + "/out");
  REQUIRE(rs.size() == 4);
  for (const auto& r : rs) {
    CHECK(r["T_min"] == 131.25);  // the paper area's, as `train` reports it
    CHECK(r["history"].size() >= 1);
  }
  const Out p = sh(bin + " plot " + dir + "/out 2>&1");
  INFO(p.out);
  REQUIRE(p.status == 0);
  CHECK(std::filesystem::file_size(dir + "/out/figures/convergence.png") > 20000);
  const Out svg = sh("cat " + dir + "/out/figures/convergence.svg");
  // Both panels and the T_min line, named.
  CHECK_THAT(svg.out, Catch::Matchers::Contains("comm.radius = 20") && Catch::Matchers::Contains("comm.radius = 60") &&
                          Catch::Matchers::Contains("T_min = 131.25 s"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("every figure the docs show is drawn by uavcov plot from the results in docs/results-data", "[batch][plot]") {
  const std::string src = uavcov::test::source_dir();
  const std::string dir = "/tmp/uavcov-test-docfigures-" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  const Out o = sh("cd " + src + " && bash tools/figures.sh " + dir + " 2>&1");
  INFO(o.out);
  REQUIRE(o.status == 0);
  // Every image a doc names, where tools/figures.sh puts it (the screenshots of uavcov view
  // come from tools/view-screenshots.sh instead).
  int checked = 0;
  for (const auto& e : std::filesystem::directory_iterator(src + "/docs")) {
    if (e.path().extension() != ".md") continue;
    std::ifstream in(e.path());
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (std::size_t at = text.find("](", 0); at != std::string::npos; at = text.find("](", at + 2)) {
      const std::string link = text.substr(at + 2, text.find(')', at) - at - 2);
      if (link.size() < 4 || link.substr(link.size() - 4) != ".png") continue;
      if (link.rfind("figures/view-", 0) == 0) continue;
      std::string drawn;
      if (link.rfind("figures/", 0) == 0) drawn = dir + "/" + link.substr(8);
      else if (link.rfind("results-data/baseline/figures/", 0) == 0) drawn = dir + "/baseline/" + link.substr(30);
      else if (link.rfind("results-data/planner/figures/", 0) == 0) drawn = dir + "/planner/" + link.substr(29);
      else if (link.rfind("results-data/python-example/", 0) == 0) drawn = dir + "/python-example/" + link.substr(28);
      INFO(e.path().filename().string() + " shows " + link);
      REQUIRE(!drawn.empty());  // a figure of no committed results
      CHECK(std::filesystem::exists(drawn));
      CHECK(std::filesystem::exists(src + "/docs/" + link));
      ++checked;
    }
  }
  CHECK(checked >= 10);
  std::filesystem::remove_all(dir);
}

TEST_CASE("uavcov plot of a recording draws its untrained and greedy episodes, replayed and checked, and a diverging replay writes none", "[batch][plot]") {
  const std::string bin = UAVCOV_BIN;
  const std::string dir = "/tmp/uavcov-test-plotrec-" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  REQUIRE(sh(bin + " train --algo miq --episodes 2 --record " + dir + "/run.mcap --out " + dir + "/train > /dev/null").status == 0);
  const Out o = sh(bin + " plot " + dir + "/run.mcap 2>&1");
  INFO(o.out);
  REQUIRE(o.status == 0);
  CHECK(o.out.find("identical: ") != std::string::npos);
  // Episode 0 is the untrained one, 3 the trained test: the very files train --out wrote.
  for (const auto& [episode, kind] : {std::pair<std::string, std::string>{"0", "untrained"}, {"3", "trained"}}) {
    const std::string e = dir + "/run-plot/episodes/episode-" + episode;
    INFO(e);
    CHECK(std::filesystem::file_size(e + "/episode.png") > 20000);
    CHECK(uavcov::test::read_all(e + "/trajectory.csv") == uavcov::test::read_all(dir + "/train/" + kind + "/trajectory.csv"));
    CHECK(uavcov::test::read_all(e + "/coverage.csv") == uavcov::test::read_all(dir + "/train/" + kind + "/coverage.csv"));
  }
  CHECK(!std::filesystem::exists(dir + "/run-plot/episodes/episode-1"));  // a learning episode: no files, as a fleet's world
  const Out d = sh(bin + " replay " + dir + "/run.mcap --check --set miq.p_start=0.3 --out " + dir + "/other 2>&1");
  CHECK(d.status == 1);
  CHECK(d.out.find("no episode files written") != std::string::npos);
  CHECK(!std::filesystem::exists(dir + "/other"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a batch's compare entries write compare.md and compare.json beside its summary, as uavcov compare gives them", "[batch][compare]") {
  const std::string dir = tmp("batch-compare");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string f = write(dir + "/c.yaml", "base: " + base() +
                                                   "\nalgos: [sweep, route, miq]\ninits: 5\ngrid:\n  comm.radius: [20, 50]\n"
                                                   "compare:\n  - against: algo=route\n    by: [comm.radius]\n"
                                                   "  - a: algo=miq,comm.radius=50\n    b: algo=sweep,comm.radius=50\n");
  const Out o = sh(bin + " batch " + f + " --out " + dir + "/out 2>&1");
  INFO(o.out);
  REQUIRE(o.status == 0);
  CHECK_THAT(o.out, Contains("compare.md"));
  const json written = json::parse(uavcov::test::read_all(dir + "/out/compare.json"));
  REQUIRE(written.size() == 2);
  // The very figures `uavcov compare` gives for the same selections.
  const json against = json::parse(sh(bin + " compare " + dir + "/out --against algo=route --by comm.radius --json").out);
  CHECK(written[0]["comparisons"] == against["comparisons"]);
  CHECK(written[0]["comparisons"].size() == 4);  // sweep and miq against route, at each r_c
  const json ab = json::parse(
      sh(bin + " compare " + dir + "/out:algo=miq,comm.radius=50 " + dir + "/out:algo=sweep,comm.radius=50 --json").out);
  CHECK(written[1]["comparisons"] == ab["comparisons"]);
  CHECK(written[1]["comparisons"][0]["n"] == 5);
  const std::string md = uavcov::test::read_all(dir + "/out/compare.md");
  CHECK_THAT(md, Contains("## every method against algo=route, by comm.radius") && Contains("## algo=miq,comm.radius=50 against algo=sweep,comm.radius=50") &&
                     Contains("| --- |"));
  // A comparison that cannot be made is said, names its entry, and fails the batch; the rows stay.
  const std::string g = write(dir + "/g.yaml", "base: " + base() + "\nalgos: [sweep]\ninits: 2\ncompare:\n  - against: algo=route\n");
  const Out none = sh(bin + " batch " + g + " --out " + dir + "/none 2>&1");
  CHECK(none.status == 1);
  CHECK_THAT(none.out, Contains("g.yaml:5:5") && Contains("could not be made"));
  CHECK(rows(dir + "/none").size() == 2);
  // Bad entries are refused before anything runs, naming the file, line and key.
  for (const auto& [text, says] : std::vector<std::pair<std::string, std::string>>{
           {"compare:\n  - a: algo=miq\n", "key 'compare[0]': give either against, or both a and b"},
           {"compare:\n  - against: route\n", "key 'compare[0].against': the selection: 'route' is not KEY=VALUE"},
           {"compare:\n  - versus: algo=miq\n", "key 'compare[0].versus': unknown"},
           {"compare: algo=miq\n", "key 'compare': a list of"}}) {
    const std::string b = write(dir + "/b.yaml", "base: " + base() + "\nalgos: [sweep]\ninits: 2\n" + text);
    const Out r = sh(bin + " batch " + b + " --out " + dir + "/bad 2>&1; echo status $?");
    CHECK_THAT(r.out, Contains("b.yaml:") && Contains(says) && Contains("status 2"));
    CHECK_FALSE(std::filesystem::exists(dir + "/bad/runs.jsonl"));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("uavcov compare pairs two methods on the initial conditions they share, and refuses what it cannot pair", "[batch][compare]") {
  const std::string dir = tmp("compare");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  // Two folders: the planners on the paper's area (6 initial conditions), and MI-Q untrained on
  // 4 of them plus, in another part, a 60 m area whose starts are other positions.
  const std::string fa = write(dir + "/a.yaml", "parts:\n  p:\n    base: " + base() +
                                                    "\n    algos: [sweep, route]\n    inits: 6\n");
  const std::string fb = write(dir + "/b.yaml", "parts:\n  p:\n    base: " + base() +
                                                    "\n    algos: [miq]\n    inits: 4\n  other:\n    base: " + base() +
                                                    "\n    algos: [miq]\n    inits: 4\n    set:\n      area.width: 60\n");
  REQUIRE(sh(bin + " batch " + fa + " --out " + dir + "/A > /dev/null 2>&1").status == 0);
  REQUIRE(sh(bin + " batch " + fb + " --out " + dir + "/B > /dev/null 2>&1").status == 0);
  auto T_of = [&](const std::string& d, const std::string& algo, const std::string& part, int init) {
    for (const json& r : rows(d))
      if (r["algo"] == algo && r.value("part", "") == part && r["init"] == init) return r["T"].get<double>();
    FAIL("no row");
    return 0.0;
  };
  const Out o = sh(bin + " compare " + dir + "/A:algo=route " + dir + "/B:part=p --json 2>&1");
  INFO(o.out);
  REQUIRE(o.status == 0);
  const json j = json::parse(o.out);
  REQUIRE(j["comparisons"].size() == 1);
  const json& c = j["comparisons"][0];
  CHECK(c["n"] == 4);  // the four initial conditions of seed 1 both ran; the area of 60 m is another start
  CHECK(c["unpaired_a"] == 2);
  double diff = 0;
  int wins = 0, ties = 0, losses = 0;
  for (int k = 0; k < 4; ++k) {
    const double a = T_of(dir + "/A", "route", "p", k), b = T_of(dir + "/B", "miq", "p", k);
    diff += (a - b) / 4;
    wins += a < b;
    ties += a == b;
    losses += a > b;
  }
  CHECK(c["mean_diff"].get<double>() == Approx(diff));
  CHECK(c["wins"] == wins);
  CHECK(c["ties"] == ties);
  CHECK(c["losses"] == losses);
  CHECK(c["ci95"][0].get<double>() <= c["mean_diff"].get<double>());
  CHECK(c["ci95"][1].get<double>() >= c["mean_diff"].get<double>());
  CHECK(j["unchecked_rows"] == 0);
  // One folder against one of its methods: every other method (sweep here) against it.
  const Out one = sh(bin + " compare " + dir + "/A --against algo=route 2>&1");
  INFO(one.out);
  CHECK(one.status == 0);
  CHECK_THAT(one.out, Contains("sweep") && Contains("route"));
  // Each group's methods are named by their own rows: with --by algo, the route's group says
  // route on both sides (it once named every group after the side's first row).
  const Out by_algo = sh(bin + " compare " + dir + "/A " + dir + "/A --by algo --json 2>&1");
  INFO(by_algo.out);
  REQUIRE(by_algo.status == 0);
  for (const json& g : json::parse(by_algo.out)["comparisons"]) {
    const std::string algo = g["group"].get<std::string>().substr(5);
    CHECK_THAT(g["a"].get<std::string>(), Contains(algo));
    CHECK_THAT(g["b"].get<std::string>(), Contains(algo));
  }
  // Markdown for the docs.
  CHECK_THAT(sh(bin + " compare " + dir + "/A:algo=route " + dir + "/A:algo=sweep --markdown").out, Contains("| --- |"));
  // What cannot be paired is refused, naming why.
  const Out amb = sh(bin + " compare " + dir + "/A " + dir + "/B:part=p 2>&1");
  CHECK(amb.status == 2);
  CHECK_THAT(amb.out, Contains("they differ in algo (sweep, route)") || Contains("they differ in algo (route, sweep)"));
  const Out none = sh(bin + " compare " + dir + "/A:algo=route " + dir + "/B:part=other 2>&1");
  CHECK(none.status == 2);
  CHECK_THAT(none.out, Contains("share no initial condition"));
  CHECK_THAT(sh(bin + " compare " + dir + "/A:colour=red " + dir + "/B 2>&1").out, Contains("'colour' is no key of the rows"));
  CHECK_THAT(sh(bin + " compare " + dir + "/A:algo=route " + dir + "/B:part=p --by nonsense.key 2>&1").out,
             Contains("--by nonsense.key"));
  CHECK_THAT(sh(bin + " compare " + dir + "/nowhere " + dir + "/B 2>&1").out, Contains("not a folder"));
  CHECK_THAT(sh(bin + " compare " + dir + "/A 2>&1").out, Contains("--against"));
  // A row edited after the batch wrote it is refused, naming the file and line.
  {
    std::ifstream in(dir + "/B/runs.jsonl");
    std::stringstream all;
    all << in.rdbuf();
    std::string text = all.str();
    const auto at = text.find("\"T\":");
    REQUIRE(at != std::string::npos);
    text.insert(at + 4, "9");  // T = 9174.0 s
    std::ofstream(dir + "/B/runs.jsonl") << text;
  }
  const Out edited = sh(bin + " compare " + dir + "/A:algo=route " + dir + "/B:part=p 2>&1");
  CHECK(edited.status == 2);
  CHECK_THAT(edited.out, Contains("runs.jsonl:1: the row does not match its check"));
  std::filesystem::remove_all(dir);
}
