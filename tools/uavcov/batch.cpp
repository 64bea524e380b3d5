#include "batch.h"

#include <fcntl.h>
#include <poll.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "commands.h"
#include "progress.h"
#include "uavcov/dds/trust.h"
#include "uavcov/eval.h"
#include "uavcov/fileio.h"
#include "uavcov/report.h"
#include "uavcov/rng.h"
#include "uavcov/scenario.h"

namespace uavcov::cli {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string mark(const std::string& file, const YAML::Node& n) {
  return file + ":" + std::to_string(n.Mark().line + 1) + ":" + std::to_string(n.Mark().column + 1);
}
[[noreturn]] void bad(const std::string& file, const YAML::Node& n, const std::string& key, const std::string& why) {
  throw ScenarioError(mark(file, n) + ": key '" + key + "': " + why);
}

// A YAML value as --set takes it: scalars as they are, lists and maps in flow style.
std::string flow(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  YAML::Emitter e;
  e.SetMapFormat(YAML::Flow);
  e.SetSeqFormat(YAML::Flow);
  e << n;
  return e.c_str();
}

std::string hash_hex(const std::string& s) {
  std::uint64_t h = 0xba7c4ULL;
  for (unsigned char c : s) h = splitmix64(h ^ c);
  return hex64(h);
}

std::vector<std::string> scalar_list(const std::string& file, const YAML::Node& n, const std::string& key) {
  if (!n.IsSequence() || n.size() == 0) bad(file, n, key, "a non-empty list");
  std::vector<std::string> v;
  for (const auto& x : n) v.push_back(flow(x));
  return v;
}

// The top-level `compare:` list: each entry {against: SELECTION} or {a: SELECTION, b:
// SELECTION}, with an optional `by: [KEY, ...]`; a selection is KEY=VALUE,... as compare takes it.
std::vector<BatchCompare> load_compares(const std::string& file, const YAML::Node& list) {
  const char* what = "a list of {against: KEY=VALUE,...} or {a: KEY=VALUE,..., b: KEY=VALUE,...}, each with an optional by: [KEY, ...]";
  if (!list.IsSequence() || list.size() == 0) bad(file, list, "compare", what);
  std::vector<BatchCompare> out;
  for (std::size_t k = 0; k < list.size(); ++k) {
    const YAML::Node& e = list[k];
    const std::string key = "compare[" + std::to_string(k) + "]";
    if (!e.IsMap()) bad(file, e, key, what);
    BatchCompare c;
    c.where = mark(file, e);
    for (const auto& kv : e) {
      const std::string name = kv.first.Scalar();
      if (name == "by") {
        c.by = kv.second.IsScalar() ? std::vector<std::string>{kv.second.Scalar()} : scalar_list(file, kv.second, key + ".by");
        continue;
      }
      if (name != "against" && name != "a" && name != "b") bad(file, kv.first, key + "." + name, std::string("unknown: ") + what);
      if (!kv.second.IsScalar() || kv.second.Scalar().empty()) bad(file, kv.second, key + "." + name, "a selection KEY=VALUE,...");
      const std::string sel = kv.second.Scalar();
      try {
        parse_selection(sel, "the selection");  // compare's own syntax, checked before anything runs
      } catch (const std::invalid_argument& x) {
        bad(file, kv.second, key + "." + name, x.what());
      }
      (name == "against" ? c.against : name == "a" ? c.a : c.b) = sel;
    }
    const bool against = !c.against.empty(), any_ab = !c.a.empty() || !c.b.empty(), both_ab = !c.a.empty() && !c.b.empty();
    if (against ? any_ab : !both_ab) bad(file, e, key, "give either against, or both a and b");
    out.push_back(c);
  }
  return out;
}

const std::set<std::string> kSpecKeys = {"base", "mode", "runner", "algos", "seeds", "inits", "episodes", "set", "grid", "zip", "when"};
const char* kSpecList = "base, mode, runner, algos, seeds, inits, episodes, set, grid, zip, when";

// One part's settings: its own keys over the batch file's top-level ones. Nodes are only
// ever copied (a YAML::Node assigned to another writes through to what it refers to).
struct Spec {
  std::map<std::string, YAML::Node> v;
  void take(const YAML::Node& m) {
    for (const auto& kv : m) {
      if (kv.first.Scalar() == "parts") continue;
      v.erase(kv.first.Scalar());
      v.emplace(kv.first.Scalar(), kv.second);
    }
  }
  // The node of `key`, or one that tests false.
  YAML::Node operator[](const std::string& key) const {
    static const YAML::Node none = YAML::Load("{}");
    auto it = v.find(key);
    return it == v.end() ? static_cast<const YAML::Node&>(none)[key] : it->second;
  }
};

void check_keys(const std::string& file, const YAML::Node& m, const std::set<std::string>& allowed, const std::string& list,
                const std::string& prefix) {
  for (const auto& kv : m) {
    const std::string k = kv.first.Scalar();
    if (!allowed.count(k)) bad(file, kv.first, prefix + k, "unknown key (allowed: " + list + ")");
  }
}

// Expands one spec into `b.jobs` (kind index `kind`).
void expand(const std::string& file, const Spec& sp, const std::string& part, Batch& b, std::set<std::string>& keys_seen) {
  JobKind kind;
  kind.part = part;
  const std::string pre = part.empty() ? "" : "parts." + part + ".";
  if (!sp["base"] || !sp["base"].IsScalar())
    throw ScenarioError(file + ": key '" + pre + "base': the base scenario file is required");
  kind.base = sp["base"].Scalar();
  kind.base_path = (fs::path(file).parent_path() / kind.base).lexically_normal().string();
  if (kind.base_path.empty() || fs::path(kind.base).is_absolute()) kind.base_path = kind.base;
  if (sp["mode"]) {
    kind.mode = sp["mode"].Scalar();
    if (kind.mode != "episodes" && kind.mode != "train" && kind.mode != "curve" && kind.mode != "trajectory")
      bad(file, sp["mode"], pre + "mode", "'" + kind.mode + "' (allowed: episodes, train, curve, trajectory)");
  }
  if (sp["runner"]) {
    kind.runner = sp["runner"].Scalar();
    if (kind.runner != "inprocess" && kind.runner != "fleet")
      bad(file, sp["runner"], pre + "runner", "'" + kind.runner + "' (allowed: inprocess, fleet)");
  }
  auto count = [&](const YAML::Node& n, const std::string& key, long lo, long hi) -> long {
    std::uint64_t v = 0;
    if (!n.IsScalar() || !parse_decimal(n.Scalar(), v) || static_cast<long>(v) < lo || static_cast<long>(v) > hi)
      bad(file, n, pre + key, "'" + flow(n) + "' is not an integer from " + std::to_string(lo) + " to " + std::to_string(hi));
    return static_cast<long>(v);
  };
  if (sp["inits"]) kind.inits = static_cast<int>(count(sp["inits"], "inits", 1, 100000));
  if (sp["episodes"]) kind.episodes = count(sp["episodes"], "episodes", 1, 1000000000);
  if (kind.runner == "fleet" && kind.mode != "episodes" && kind.inits != 1)
    bad(file, sp["inits"], pre + "inits", "a fleet trains from one initial condition: inits must be 1 with mode " + kind.mode);
  if ((kind.mode == "curve" || kind.mode == "trajectory") && kind.inits != 1)
    bad(file, sp["inits"], pre + "inits", "mode " + kind.mode + ": one initial condition per job");
  if (kind.mode == "trajectory" && kind.runner != "inprocess")
    bad(file, sp["runner"], pre + "runner", "mode trajectory records in-process runs only");
  std::vector<std::string> algos = {"miq"};
  if (sp["algos"]) {
    algos = scalar_list(file, sp["algos"], pre + "algos");
    for (const auto& a : algos) {
      Algorithm algo = Algorithm::Miq;
      try {
        algo = parse_algorithm(a);
      } catch (const ScenarioError&) {
        bad(file, sp["algos"], pre + "algos", "'" + a + "' (allowed: mcq, miq, sweep, route)");
      }
      // A planner's trajectory is its one episode (job_command); train and curve train.
      if (!learns(algo) && kind.mode != "episodes" && kind.mode != "trajectory")
        bad(file, sp["algos"], pre + "algos", a + " is a planner that does not learn: mode " + kind.mode +
                                                   " trains (" + a + " runs in modes episodes and trajectory)");
    }
  }
  std::vector<std::string> seeds;
  if (sp["seeds"]) {
    const YAML::Node& n = sp["seeds"];
    if (n.IsScalar()) {  // "1-10": a range
      const std::string s = n.Scalar();
      const auto dash = s.find('-');
      std::uint64_t a = 0, z = 0;
      if (dash == std::string::npos || !parse_decimal(s.substr(0, dash), a) || !parse_decimal(s.substr(dash + 1), z) || z < a ||
          z - a > 100000)
        bad(file, n, pre + "seeds", "a list of seeds or a range 'A-B'");
      for (std::uint64_t x = a; x <= z; ++x) seeds.push_back(std::to_string(x));
    } else {
      seeds = scalar_list(file, n, pre + "seeds");
      for (const auto& s : seeds) {
        std::uint64_t v = 0;
        if (!parse_decimal(s, v)) bad(file, n, pre + "seeds", "'" + s + "' is not a decimal seed");
      }
    }
  }
  std::vector<std::pair<std::string, std::string>> fixed;
  std::vector<YAML::Node> fixed_nodes;
  if (sp["set"]) {
    if (!sp["set"].IsMap()) bad(file, sp["set"], pre + "set", "a map of scenario keys to values");
    for (const auto& kv : sp["set"]) {
      fixed.emplace_back(kv.first.Scalar(), flow(kv.second));
      fixed_nodes.push_back(kv.first);
    }
  }
  // The grid: a cartesian product of the `grid` lists, times the rows of the `zip` lists.
  std::vector<std::pair<std::string, std::vector<std::string>>> grid, zip;
  std::vector<YAML::Node> grid_nodes, zip_nodes;
  for (const char* section : {"grid", "zip"}) {
    const YAML::Node& node = std::string(section) == "grid" ? sp["grid"] : sp["zip"];
    if (!node) continue;
    if (!node.IsMap()) bad(file, node, pre + section, "a map of scenario keys to lists of values");
    for (const auto& kv : node) {
      auto& dst = std::string(section) == "grid" ? grid : zip;
      dst.emplace_back(kv.first.Scalar(), scalar_list(file, kv.second, pre + section + "." + kv.first.Scalar()));
      (std::string(section) == "grid" ? grid_nodes : zip_nodes).push_back(kv.first);
    }
  }
  // `when`: [{if: {algo: mcq, comm.radius: 10}, set: {reward.c1_T: 1.6}}, ...]: overrides
  // for the grid points whose algo, seed and keys have those values.
  struct When {
    std::vector<std::pair<std::string, std::string>> cond, set;
    YAML::Node node;
  };
  std::vector<When> whens;
  if (sp["when"]) {
    if (!sp["when"].IsSequence()) bad(file, sp["when"], pre + "when", "a list of {if: {KEY: VALUE, ...}, set: {KEY: VALUE, ...}}");
    for (std::size_t wi = 0; wi < sp["when"].size(); ++wi) {
      const YAML::Node w = sp["when"][wi];
      if (!w.IsMap() || !w["if"] || !w["if"].IsMap() || !w["set"] || !w["set"].IsMap() || w.size() != 2)
        bad(file, w, pre + "when", "each rule is {if: {KEY: VALUE, ...}, set: {KEY: VALUE, ...}}");
      When r;
      r.node = w;
      for (const auto& kv : w["if"]) r.cond.emplace_back(kv.first.Scalar(), flow(kv.second));
      for (const auto& kv : w["set"]) r.set.emplace_back(kv.first.Scalar(), flow(kv.second));
      for (const auto& [k, v] : r.cond) {
        bool known = k == "algo" || k == "seed";
        for (const auto& g : grid) known = known || g.first == k;
        for (const auto& z : zip) known = known || z.first == k;
        if (!known) bad(file, w["if"], pre + "when.if." + k, "not algo, seed or a key of grid or zip");
      }
      whens.push_back(std::move(r));
    }
  }
  std::size_t zip_rows = 1;
  for (std::size_t k = 0; k < zip.size(); ++k) {
    if (k == 0) zip_rows = zip[k].second.size();
    if (zip[k].second.size() != zip_rows)
      bad(file, zip_nodes[k], pre + "zip." + zip[k].first,
          std::to_string(zip[k].second.size()) + " values, but zip." + zip[0].first + " has " + std::to_string(zip_rows));
  }
  std::size_t cells = zip_rows;
  for (const auto& g : grid) cells *= g.second.size();
  if (b.jobs.size() + cells * algos.size() * std::max<std::size_t>(1, seeds.size()) > 1000000)
    throw ScenarioError(file + ": more than 1,000,000 jobs");
  const std::size_t kind_index = b.kinds.size();
  b.kinds.push_back(kind);
  const std::size_t first_job = b.jobs.size();
  for (std::size_t c = 0; c < cells; ++c) {
    std::vector<std::pair<std::string, std::string>> sets = fixed;
    std::size_t rest = c;
    // The last grid key varies fastest; the zip row slowest.
    std::vector<std::pair<std::string, std::string>> point;
    for (std::size_t g = grid.size(); g-- > 0;) {
      const auto& vals = grid[g].second;
      point.insert(point.begin(), {grid[g].first, vals[rest % vals.size()]});
      rest /= vals.size();
    }
    for (const auto& z : zip) sets.emplace_back(z.first, z.second[rest]);
    sets.insert(sets.end(), point.begin(), point.end());
    for (const auto& algo : algos)
      for (std::size_t s = 0; s < std::max<std::size_t>(1, seeds.size()); ++s) {
        BatchJob j;
        j.kind = kind_index;
        j.algo = algo;
        j.sets = sets;
        j.seed = seeds.empty() ? "" : seeds[s];
        for (const When& w : whens) {
          bool match = true;
          for (const auto& [k, v] : w.cond) {
            if (k == "algo") match = match && v == algo;
            else if (k == "seed") match = match && v == j.seed;
            else {
              bool hit = false;
              for (const auto& [sk, sv] : sets) hit = hit || (sk == k && sv == v);
              match = match && hit;
            }
          }
          if (match) j.adjusted.insert(j.adjusted.end(), w.set.begin(), w.set.end());
        }
        j.key = (part.empty() ? "" : "part=" + part + "|") + "algo=" + algo;
        for (std::size_t k = fixed.size(); k < sets.size(); ++k) j.key += "|" + sets[k].first + "=" + sets[k].second;
        if (!j.seed.empty()) j.key += "|seed=" + j.seed;
        for (const auto& [k, v] : j.adjusted) j.key += "|" + k + "=" + v;
        j.id = hash_hex(j.key);
        if (!keys_seen.insert(j.key).second) throw ScenarioError(file + ": two jobs are the same run: " + j.key);
        b.jobs.push_back(std::move(j));
      }
  }
  // Every job's scenario, loaded as the job will: a wrong key or value is named before any run.
  for (std::size_t n = first_job; n < b.jobs.size(); ++n) {
    BatchJob& j = b.jobs[n];
    std::vector<std::string> o;
    for (const auto& [k, v] : j.sets) o.push_back(k + "=" + v);
    for (const auto& [k, v] : j.adjusted) o.push_back(k + "=" + v);
    if (!j.seed.empty()) o.push_back("seed=" + j.seed);
    try {
      const Scenario s = load_scenario(kind.base_path, o);
      j.area = {s.area.width, s.area.height};
      j.comm_radius = s.comm_radius;
    } catch (const ScenarioError& e) {
      // Name the batch file's line of the override at fault when the message names its key.
      const std::string what = e.what();
      auto locate = [&](const std::vector<YAML::Node>& nodes, const std::string& section) -> std::string {
        for (const auto& nd : nodes)
          if (what.find("key '" + nd.Scalar() + "'") != std::string::npos || what.find("'" + nd.Scalar() + "'") != std::string::npos)
            return mark(file, nd) + ": " + pre + section + "." + nd.Scalar() + ": ";
        return "";
      };
      std::string where = locate(grid_nodes, "grid");
      if (where.empty()) where = locate(zip_nodes, "zip");
      if (where.empty()) where = locate(fixed_nodes, "set");
      if (where.empty())
        for (const When& w : whens)
          for (const auto& kv : w.node["set"])
            if (where.empty() && what.find("'" + kv.first.Scalar() + "'") != std::string::npos)
              where = mark(file, kv.first) + ": " + pre + "when.set." + kv.first.Scalar() + ": ";
      if (where.empty()) where = file + ": job " + j.key + ": ";
      throw ScenarioError(where + what);
    }
  }
}

}  // namespace

Batch load_batch(const std::string& file) {
  Batch b;
  b.file = file;
  YAML::Node root;
  try {
    root = YAML::Load(read_file(file, "batch file", 1u << 20));
  } catch (const YAML::Exception& e) {
    throw ScenarioError(file + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
                        ": not valid YAML: " + e.msg);
  }
  if (!root.IsMap())
    throw ScenarioError(file + ": a batch file is a map (" + std::string(kSpecList) + ", parts)");
  std::set<std::string> top = kSpecKeys;
  top.insert("parts");
  top.insert("compare");
  check_keys(file, root, top, std::string(kSpecList) + ", parts, compare", "");
  if (root["compare"]) b.compares = load_compares(file, root["compare"]);
  Spec defaults;
  defaults.take(root);
  std::set<std::string> keys_seen;
  if (root["parts"]) {
    // Parts: each a batch of its own settings (over the top-level ones), in one folder.
    const YAML::Node& parts = root["parts"];
    if (!parts.IsMap() || parts.size() == 0) bad(file, parts, "parts", "a map of part names to their settings");
    for (const auto& kv : parts) {
      const std::string name = kv.first.Scalar();
      if (name.empty() || name.find_first_of("|=\\\",/ ") != std::string::npos)
        bad(file, kv.first, "parts." + name, "a part name is a plain word");
      if (!kv.second.IsMap()) bad(file, kv.second, "parts." + name, "a map of settings (" + std::string(kSpecList) + ")");
      check_keys(file, kv.second, kSpecKeys, kSpecList, "parts." + name + ".");
      Spec sp = defaults;
      sp.take(kv.second);
      expand(file, sp, name, b, keys_seen);
    }
  } else {
    expand(file, defaults, "", b, keys_seen);
  }
  std::string all = dds::build_id();
  for (const JobKind& k : b.kinds)
    all += "\n" + k.part + "|" + k.mode + "|" + k.runner + "|" + std::to_string(k.inits) + "|" + std::to_string(k.episodes) + "|" +
           k.base;
  for (const auto& j : b.jobs) {
    all += "\n" + j.key;  // the key names the grid point; the fixed `set` values count too
    for (const auto& [k, v] : j.sets) all += "|" + k + "=" + v;
  }
  b.hash = hash_hex(all);
  return b;
}

bool in_shard(const BatchJob& j, int i, int n) {
  if (n <= 1) return true;
  return std::stoull(j.id, nullptr, 16) % static_cast<unsigned long long>(n) == static_cast<unsigned long long>(i - 1);
}

namespace {

// The folder of a job's files (mode trajectory), relative to the batch's --out.
std::string files_of(const BatchJob& j) { return "files/" + j.id; }

std::vector<std::string> job_command(const Batch& b, const BatchJob& j, const std::string& out) {
  const JobKind& k = b.kind(j);
  std::vector<std::string> a = {self_exe()};
  if (k.runner == "fleet") {
    a.insert(a.end(), {"launch", k.base_path, "--algo", j.algo});
    if (k.mode == "episodes") a.insert(a.end(), {"--episodes", std::to_string(k.inits)});
    else a.push_back("--train");
    if (k.mode != "episodes" && k.episodes > 0) a.insert(a.end(), {"--train-episodes", std::to_string(k.episodes)});
  } else if (k.mode == "trajectory" && !learns(parse_algorithm(j.algo))) {
    // A planner learns nothing: its one episode (of initial condition 0), as `episode` runs it.
    a.insert(a.end(), {"episode", "--scenario", k.base_path, "--algo", j.algo, "--out", out + "/" + files_of(j) + "/planned"});
  } else if (k.mode == "curve" || k.mode == "trajectory") {
    a.insert(a.end(), {"train", "--scenario", k.base_path, "--algo", j.algo});
    if (k.episodes > 0) a.insert(a.end(), {"--episodes", std::to_string(k.episodes)});
    // The untrained and trained episodes' trajectory.csv and coverage.csv (Figures 6.1, 6.2).
    if (k.mode == "trajectory") a.insert(a.end(), {"--out", out + "/" + files_of(j)});
  } else {
    a.insert(a.end(), {"eval", "--scenario", k.base_path, "--algo", j.algo, "--inits", std::to_string(k.inits)});
    if (k.mode == "train") a.push_back("--trained");
    if (k.mode == "train" && k.episodes > 0) a.insert(a.end(), {"--episodes", std::to_string(k.episodes)});
  }
  for (const auto& [key, v] : j.sets) a.insert(a.end(), {"--set", key + "=" + v});
  for (const auto& [key, v] : j.adjusted) a.insert(a.end(), {"--set", key + "=" + v});
  if (!j.seed.empty()) a.insert(a.end(), {"--seed", j.seed});
  a.push_back("--json");
  return a;
}

// A row's check: the SHA-256 of the batch's hash and the row's text without its check. A row
// edited after the batch wrote it (by hand, by a script) no longer matches it.
std::string row_check(const std::string& batch_hash, json row) {
  row.erase("check");
  return sha256_text(batch_hash + "\n" + row.dump());
}

double num(const json& j, const char* k, double def = std::nan("")) {
  return j.contains(k) && j[k].is_number() ? j[k].get<double>() : def;
}

// training.keep_best's report (train_json, eval --trained): which policy is the row's T,
// and both greedy tests.
void keep_best_fields(json& row, const json& k) {
  row["kept"] = k.contains("kept") ? k["kept"] : json();
  row["T_greedy_final"] = num(k, "T_greedy_final");
  row["T_greedy_best"] = num(k, "T_greedy_best");
  row["probes"] = !k.contains("probes") ? json() : k["probes"].is_array() ? json(k["probes"].size()) : k["probes"];
}

// The tidy rows of one finished job: one per initial condition (one for a curve).
std::vector<json> rows_of(const Batch& b, const BatchJob& j, const json& r, double wall_s) {
  const JobKind& kind = b.kind(j);
  json base = {{"job", j.id}, {"mode", kind.mode}, {"runner", kind.runner}, {"algo", j.algo}, {"build", dds::build_id()},
               {"scenario_hash", r.contains("scenario") && r["scenario"].contains("hash") ? r["scenario"]["hash"] : json()}};
  if (!kind.part.empty()) base["part"] = kind.part;
  json over = json::object();
  for (const auto& [k, v] : j.sets) over[k] = v;
  base["overrides"] = over;
  if (!j.adjusted.empty()) {
    json adj = json::object();
    for (const auto& [k, v] : j.adjusted) adj[k] = v;
    base["adjusted"] = adj;
  }
  base["seed"] = j.seed.empty() ? json() : json(std::stoull(j.seed));
  std::vector<json> rows;
  if (kind.mode == "curve" || kind.mode == "trajectory" || (kind.runner == "fleet" && kind.mode == "train")) {
    json row = base;
    row["init"] = 0;
    // `train` prints its greedy test episode as "final"; `episode` (a planner's trajectory) is one.
    const json& fin = r.contains("final") ? r["final"] : kind.mode == "trajectory" ? r : json::object();
    row["T"] = num(fin, "T");
    row["covered"] = fin.contains("covered") ? fin["covered"] : json();
    row["min_separation"] = num(fin, "min_separation");
    row["near_miss_ticks"] = fin.contains("near_miss_ticks") ? fin["near_miss_ticks"] : json();
    // `train` and `launch --train` print it as T_untrained.
    row["T_untrained"] = r.contains("T_untrained") ? num(r, "T_untrained")
                         : r.contains("untrained") ? num(r["untrained"], "T")
                                                   : std::nan("");
    row["episodes"] = r.contains("history") ? json(r["history"].size()) : json();
    row["T_best"] = num(r, "T_best");
    if (fin.contains("T_min")) row["T_min"] = num(fin, "T_min");
    row["converged"] = r.contains("converged") ? r["converged"] : json();
    if (r.contains("keep_best")) keep_best_fields(row, r["keep_best"]);
    if (kind.mode == "curve") row["history"] = r.contains("history") ? r["history"] : json::array();
    if (kind.mode == "trajectory") {
      row["files"] = files_of(j);
      row["area"] = {j.area[0], j.area[1]};
      row["comm_radius"] = j.comm_radius;
    }
    rows.push_back(row);
  } else {
    const json& runs = r.at("runs");
    for (std::size_t k = 0; k < runs.size(); ++k) {
      json row = base;
      row["init"] = k;
      const json& x = runs[k];
      if (kind.mode == "train") {
        row["T"] = num(x, "T_trained");
        row["T_untrained"] = num(x, "T_untrained");
        row["episodes"] = x.contains("episodes") ? x["episodes"] : json();
        // Of the greedy test episode after training.
        row["covered"] = x.contains("covered") ? x["covered"] : json();
        row["min_separation"] = num(x, "min_separation");
        row["near_miss_ticks"] = x.contains("near_miss_ticks") ? x["near_miss_ticks"] : json();
        if (x.contains("T_best")) row["T_best"] = num(x, "T_best");
        if (x.contains("keep_best")) keep_best_fields(row, x["keep_best"]);
      } else {
        row["T"] = num(x, "T");
        row["covered"] = x.contains("covered") ? x["covered"] : json();
        row["min_separation"] = num(x, "min_separation");
        row["near_miss_ticks"] = x.contains("near_miss_ticks") ? x["near_miss_ticks"] : json();
        row["episodes"] = 1;
      }
      rows.push_back(row);
    }
  }
  for (auto& row : rows) {
    row["of"] = rows.size();
    row["wall_s"] = wall_s / static_cast<double>(rows.size());
    row["check"] = row_check(b.hash, row);
  }
  return rows;
}

// runs.jsonl as it stands: the rows of complete jobs (a job's rows are written in one write;
// a torn last line or a job with fewer rows than it announces is dropped and run again).
std::map<std::string, std::vector<json>> read_rows(const std::string& path, const std::string& batch_hash, bool& dropped) {
  std::map<std::string, std::vector<json>> by_job;
  dropped = false;
  std::ifstream in(path);
  int n = 0;
  for (std::string line; std::getline(in, line);) {
    ++n;
    if (line.empty()) continue;
    json r;
    try {
      r = json::parse(line);
      r.at("job").get<std::string>();
    } catch (const std::exception&) {
      dropped = true;  // a torn row
      continue;
    }
    // A whole row that is not the batch's own: refused, never summed.
    if (!r.contains("check") || !r["check"].is_string() || r["check"].get<std::string>() != row_check(batch_hash, r))
      throw std::invalid_argument(path + ":" + std::to_string(n) + ": the row of job " + r["job"].get<std::string>() +
                                  " does not match its check (edited since the batch wrote it, or written by a build "
                                  "before rows had checks): run that batch again in a new folder");
    by_job[r["job"].get<std::string>()].push_back(std::move(r));
  }
  for (auto it = by_job.begin(); it != by_job.end();) {
    if (it->second.size() != it->second.front().value("of", std::size_t{0})) {
      dropped = true;
      it = by_job.erase(it);
    } else {
      ++it;
    }
  }
  return by_job;
}

std::string csv_cell(const json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) {
    std::string s = v.get<std::string>();
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
  }
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (!std::isfinite(d)) return "";
    char b[32];
    std::snprintf(b, sizeof b, "%.17g", d);
    return b;
  }
  return v.dump();
}

// The grid cell of a row: its part, algorithm and overrides (seeds and inits are pooled).
std::string cell_of(const json& r) {
  std::string c = (r.contains("part") ? "part=" + r["part"].get<std::string>() + "|" : std::string()) +
                  "algo=" + r["algo"].get<std::string>();
  for (const auto& [k, v] : r["overrides"].items()) c += "|" + k + "=" + v.get<std::string>();
  return c;
}

void write_outputs(const std::string& dir, const Batch& b, const std::vector<json>& rows) {
  std::vector<std::string> keys;
  for (const auto& j : b.jobs)
    for (const auto& [k, v] : j.sets)
      if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
  const bool parts = !b.kinds.front().part.empty();
  bool adjusted = false;
  for (const auto& j : b.jobs) adjusted = adjusted || !j.adjusted.empty();
  auto adjusted_of = [](const json& r) {
    std::string a;
    if (r.contains("adjusted"))
      for (const auto& [k, v] : r["adjusted"].items()) a += (a.empty() ? "" : " ") + k + "=" + v.get<std::string>();
    return a;
  };
  // runs.csv: the rows of runs.jsonl, one column per override.
  std::string csv = parts ? "job,part,mode,algo" : "job,algo";
  for (const auto& k : keys) csv += "," + csv_cell(json(k));
  if (adjusted) csv += ",adjusted";
  csv += ",seed,init,T,covered,min_separation,T_untrained,episodes,scenario_hash,build,wall_s\n";
  for (const auto& r : rows) {
    csv += csv_cell(r["job"]) + (parts ? "," + csv_cell(r["part"]) + "," + csv_cell(r["mode"]) : std::string()) + "," +
           csv_cell(r["algo"]);
    for (const auto& k : keys) csv += "," + (r["overrides"].contains(k) ? csv_cell(r["overrides"][k]) : std::string());
    if (adjusted) csv += "," + csv_cell(json(adjusted_of(r)));
    for (const char* f : {"seed", "init", "T", "covered", "min_separation", "T_untrained", "episodes", "scenario_hash", "build", "wall_s"})
      csv += "," + (r.contains(f) ? csv_cell(r[f]) : std::string());
    csv += "\n";
  }
  write_file_atomic(dir + "/runs.csv", csv);
  // summary: per grid cell n, T mean, s² (6.3), the 95 % interval of the mean (normal
  // approximation, 1.96 s / sqrt(n)), the covered fraction and the smallest separation.
  std::vector<std::string> order;
  std::map<std::string, std::vector<const json*>> cells;
  for (const auto& r : rows) {
    const std::string c = cell_of(r);
    if (!cells.count(c)) order.push_back(c);
    cells[c].push_back(&r);
  }
  std::string s = parts ? "part,mode,algo" : "algo";
  for (const auto& k : keys) s += "," + csv_cell(json(k));
  if (adjusted) s += ",adjusted";
  s += ",n,T_mean,T_var,ci95_low,ci95_high,covered_fraction,min_separation,near_miss_ticks\n";
  std::string md = parts ? "| part | algo |" : "| algo |";
  for (const auto& k : keys) md += " " + k + " |";
  md += " n | T̄ (s) | s² | 95 % CI of T̄ | covered | min separation (m) | near-miss ticks per run |\n|---|";
  if (parts) md += "---|";
  for (std::size_t k = 0; k < keys.size(); ++k) md += "---|";
  md += "---|---|---|---|---|---|---|\n";
  json summary = json::array();
  for (const auto& c : order) {
    const auto& rs = cells[c];
    std::vector<double> T;
    int covered = 0, known = 0, near_n = 0;
    double sep = std::numeric_limits<double>::infinity(), near = 0;
    for (const json* r : rs) {
      T.push_back((*r)["T"].get<double>());
      if ((*r)["covered"].is_boolean()) {
        ++known;
        covered += (*r)["covered"].get<bool>() ? 1 : 0;
      }
      if ((*r)["min_separation"].is_number()) sep = std::min(sep, (*r)["min_separation"].get<double>());
      if (r->contains("near_miss_ticks") && (*r)["near_miss_ticks"].is_number()) {
        near += (*r)["near_miss_ticks"].get<double>();
        ++near_n;
      }
    }
    double mean = 0, var = 0;
    mean_and_variance(T, mean, var);
    const double half = T.size() > 1 ? 1.96 * std::sqrt(var / static_cast<double>(T.size())) : 0.0;
    const json& first = *rs.front();
    const std::string adj = adjusted_of(first);
    if (parts) {
      s += csv_cell(first["part"]) + "," + csv_cell(first["mode"]) + ",";
      md += "| " + first["part"].get<std::string>() + " ";
    }
    s += csv_cell(first["algo"]);
    md += "| " + first["algo"].get<std::string>() + (adj.empty() ? "" : " (" + adj + ")") + " |";
    json row = {{"algo", first["algo"]}, {"mode", first["mode"]}, {"overrides", first["overrides"]}, {"n", T.size()},
                {"T_mean", mean}, {"T_var", var}, {"ci95", {mean - half, mean + half}}};
    if (parts) row["part"] = first["part"];
    if (first.contains("adjusted")) row["adjusted"] = first["adjusted"];
    for (const auto& k : keys) {
      const std::string v = first["overrides"].contains(k) ? first["overrides"][k].get<std::string>() : "";
      s += "," + csv_cell(json(v));
      md += " " + v + " |";
    }
    if (adjusted) s += "," + csv_cell(json(adj));
    char b[256];
    std::snprintf(b, sizeof b, ",%zu,%.17g,%.17g,%.17g,%.17g", T.size(), mean, var, mean - half, mean + half);
    s += b;
    s += "," + (known ? csv_cell(json(static_cast<double>(covered) / known)) : std::string()) + "," +
         (std::isfinite(sep) ? csv_cell(json(sep)) : std::string()) + "," +
         (near_n ? csv_cell(json(near / near_n)) : std::string()) + "\n";
    std::snprintf(b, sizeof b, " %zu | %.2f | %.1f | %.2f – %.2f |", T.size(), mean, var, mean - half, mean + half);
    md += b;
    md += known ? " " + std::to_string(static_cast<int>(std::lround(100.0 * covered / known))) + " % |" : " |";
    if (std::isfinite(sep)) {
      std::snprintf(b, sizeof b, " %.2f |", sep);
      md += b;
    } else {
      md += " |";
    }
    if (near_n) {
      std::snprintf(b, sizeof b, " %.1f |\n", near / near_n);
      md += b;
    } else {
      md += " |\n";
    }
    row["covered_fraction"] = known ? json(static_cast<double>(covered) / known) : json();
    row["min_separation"] = std::isfinite(sep) ? json(sep) : json();
    row["near_miss_ticks"] = near_n ? json(near / near_n) : json();
    summary.push_back(row);
  }
  write_file_atomic(dir + "/summary.csv", s);
  write_file_atomic(dir + "/summary.md", md);
  write_file_atomic(dir + "/summary.json", summary.dump(1) + "\n");
}

// The batch's `compare:` entries on its own folder, into compare.md and compare.json; false
// (and one line each) for an entry that could not be made. The rows stay as they are.
bool write_comparisons(const std::string& dir, const Batch& b) {
  if (b.compares.empty()) return true;
  std::string md = "# Paired comparisons\n\nWritten by `uavcov batch` from the `compare:` entries of " + b.file +
                   " (docs/batches.md, \"Paired comparisons\"): A − B over the initial conditions both share.\n";
  json all = json::array();
  bool ok = true;
  for (const BatchCompare& c : b.compares) {
    CompareArgs a;
    a.by = c.by;
    std::string title;
    if (!c.against.empty()) {
      a.sides = {dir};
      a.against = c.against;
      title = "every method against " + c.against;
    } else {
      a.sides = {dir + ":" + c.a, dir + ":" + c.b};
      title = c.a + " against " + c.b;
    }
    if (!c.by.empty()) title += fmt::format(", by {}", fmt::join(c.by, ", "));
    md += "\n## " + title + "\n\n";
    try {
      json r = compare_report(a);
      md += compare_text(r, true);
      r["entry"] = c.where;
      all.push_back(r);
    } catch (const std::exception& e) {
      ok = false;
      std::fprintf(stderr, "batch: the comparison of %s could not be made: %s\n", c.where.c_str(), e.what());
      md += std::string("Not made: ") + e.what() + "\n";
      all.push_back({{"entry", c.where}, {"error", e.what()}});
    }
  }
  write_file_atomic(dir + "/compare.md", md);
  write_file_atomic(dir + "/compare.json", all.dump(1) + "\n");
  return ok;
}

json batch_manifest(const Batch& b, int si, int sn) {
  json jobs = json::array();
  for (const auto& j : b.jobs) jobs.push_back({{"id", j.id}, {"key", j.key}});
  json kinds = json::array();
  for (const JobKind& k : b.kinds)
    kinds.push_back({{"part", k.part}, {"base", k.base}, {"mode", k.mode}, {"runner", k.runner}, {"inits", k.inits},
                     {"episodes", k.episodes}});
  return {{"batch", b.file}, {"batch_sha256", sha256_text(read_file(b.file, "batch file", kMaxScenarioBytes))}, {"hash", b.hash},
          {"kinds", kinds}, {"shard", std::to_string(si) + "/" + std::to_string(sn)}, {"jobs", jobs}};
}

struct Running {
  pid_t pid;
  int out;  // stdout pipe
  std::string text;
  std::size_t job;
  std::chrono::steady_clock::time_point t0;
};

}  // namespace

int run_batch(const BatchArgs& a) {
  const Batch b = load_batch(a.file);
  if (a.shard_n < 1 || a.shard_i < 1 || a.shard_i > a.shard_n)
    throw std::invalid_argument("--shard I/N: 1 <= I <= N");
  check_writable_folder(a.out, "--out");
  fs::create_directories(a.out + "/logs");
  const std::string manifest = a.out + "/batch.json";
  if (fs::exists(manifest)) {
    const json m = json::parse(read_file(manifest, "batch manifest", 64u << 20));
    if (m.value("hash", "") != b.hash || m.value("shard", "") != std::to_string(a.shard_i) + "/" + std::to_string(a.shard_n))
      throw std::invalid_argument("--out " + a.out + " holds another batch (or shard, or build): " + m.value("batch", "?") +
                                  " shard " + m.value("shard", "?") + "; use another folder");
  } else {
    write_file_atomic(manifest, batch_manifest(b, a.shard_i, a.shard_n).dump(1) + "\n");
  }
  const std::string rows_path = a.out + "/runs.jsonl";
  bool dropped = false;
  auto done = read_rows(rows_path, b.hash, dropped);
  if (dropped) {  // rewrite without the torn or partial rows
    std::string text;
    for (const auto& j : b.jobs)
      if (done.count(j.id))
        for (const auto& r : done[j.id]) text += r.dump() + "\n";
    write_file_atomic(rows_path, text);
    spdlog::warn("{}: dropped the rows of runs cut off by a kill; they run again", rows_path);
  }
  std::vector<std::size_t> todo;
  std::size_t mine = 0;
  for (std::size_t k = 0; k < b.jobs.size(); ++k) {
    if (!in_shard(b.jobs[k], a.shard_i, a.shard_n)) continue;
    ++mine;
    if (!done.count(b.jobs[k].id)) todo.push_back(k);
  }
  const int workers = a.jobs > 0 ? a.jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::fprintf(stderr, "batch %s: %zu jobs in shard %d/%d, %zu done, %zu to run on %d workers\n", b.file.c_str(), mine,
               a.shard_i, a.shard_n, mine - todo.size(), todo.size(), workers);
  const int fd = ::open(rows_path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(rows_path + ": cannot open for appending: " + std::strerror(errno));
  const bool tty = stderr_is_terminal();
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Running> running;
  std::size_t next = 0, finished = 0, failed = 0;
  auto progress = [&] {
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double rate = el > 0 ? static_cast<double>(finished) / el : 0;
    const double eta = rate > 0 ? static_cast<double>(todo.size() - finished) / rate : 0;
    char line[256];
    const int w = 30, fill = todo.empty() ? w : static_cast<int>(w * finished / todo.size());
    std::snprintf(line, sizeof line, "[%s%s] %zu/%zu jobs, %.2f/s, ETA %d:%02d%s", std::string(static_cast<std::size_t>(fill), '#').c_str(),
                  std::string(static_cast<std::size_t>(w - fill), '.').c_str(), finished, todo.size(), rate,
                  static_cast<int>(eta) / 60, static_cast<int>(eta) % 60, failed ? (", " + std::to_string(failed) + " failed").c_str() : "");
    if (tty) std::fprintf(stderr, "\r%s", line);
    else std::fprintf(stderr, "batch: %s\n", line);
  };
  while (next < todo.size() || !running.empty()) {
    while (next < todo.size() && static_cast<int>(running.size()) < workers) {
      const BatchJob& j = b.jobs[todo[next]];
      // Its result on a pipe, its log in logs/; it gets SIGTERM if the batch dies.
      const Child c = spawn("job " + j.id, job_command(b, j, a.out), true, a.out + "/logs/" + j.id + ".log", true);
      running.push_back({c.pid, c.out_fd, "", todo[next], std::chrono::steady_clock::now()});
      ++next;
    }
    std::vector<pollfd> fds;
    for (const auto& r : running) fds.push_back({r.out, POLLIN, 0});
    ::poll(fds.data(), fds.size(), 1000);
    for (std::size_t k = 0; k < running.size();) {
      Running& r = running[k];
      char buf[65536];
      const ssize_t n = (fds[k].revents & (POLLIN | POLLHUP)) ? ::read(r.out, buf, sizeof buf) : -1;
      if (n > 0) {
        r.text.append(buf, static_cast<std::size_t>(n));
        ++k;
        continue;
      }
      if (n != 0) {
        ++k;
        continue;
      }
      ::close(r.out);
      int st = 0;
      ::waitpid(r.pid, &st, 0);
      const BatchJob& j = b.jobs[r.job];
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - r.t0).count();
      bool ok = WIFEXITED(st) && WEXITSTATUS(st) == 0;
      std::vector<json> rows;
      if (ok) {
        try {
          rows = rows_of(b, j, json::parse(r.text), wall);
        } catch (const std::exception& e) {
          ok = false;
          spdlog::error("job {} ({}): its output is not a result: {}", j.id, j.key, e.what());
        }
      }
      if (ok && !rows.empty()) {
        std::string text;
        for (const auto& row : rows) text += row.dump() + "\n";
        if (::write(fd, text.data(), text.size()) != static_cast<ssize_t>(text.size()) || ::fsync(fd) != 0)
          throw std::runtime_error(rows_path + ": cannot append: " + std::strerror(errno));
        for (auto& row : rows) done[j.id].push_back(row);
      } else {
        ++failed;
        spdlog::error("job {} ({}) failed (exit status {}): see {}/logs/{}.log", j.id, j.key,
                      WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st), a.out, j.id);
      }
      ++finished;
      progress();
      // Its poll result goes with it: the next job's must not be read as this one's (a read
      // of a job with nothing to say would stall every other worker until it ended).
      running.erase(running.begin() + static_cast<long>(k));
      fds.erase(fds.begin() + static_cast<long>(k));
    }
  }
  ::close(fd);
  if (tty && !todo.empty()) std::fprintf(stderr, "\n");
  std::vector<json> rows;
  for (const auto& j : b.jobs)
    if (done.count(j.id) && in_shard(j, a.shard_i, a.shard_n))
      for (const auto& r : done[j.id]) rows.push_back(r);
  write_outputs(a.out, b, rows);
  // A shard's rows are a slice: its comparisons are made by `batch merge`.
  const bool compared = a.shard_n > 1 || write_comparisons(a.out, b);
  std::fprintf(stderr, "batch: %zu rows of %zu jobs in %s (runs.jsonl, runs.csv, summary.csv, summary.md%s)%s\n", rows.size(),
               mine - failed, a.out.c_str(), b.compares.empty() || a.shard_n > 1 ? "" : ", compare.md",
               failed ? "; failed jobs run again when the command is repeated" : "");
  return failed || !compared ? 1 : 0;
}

int run_batch_merge(const BatchArgs& a) {
  if (a.merge_dirs.empty()) throw std::invalid_argument("batch merge: give the shard folders");
  json first;
  std::vector<json> manifests;
  for (const auto& d : a.merge_dirs) {
    const std::string path = d + "/batch.json";
    const json m = json::parse(read_file(path, "batch manifest", 64u << 20), nullptr, false);
    if (!m.is_object() || !m.contains("batch") || !m["batch"].is_string() || !m.contains("hash") || !m["hash"].is_string() ||
        !m.contains("batch_sha256") || !m["batch_sha256"].is_string())
      throw std::invalid_argument(path + ": not a batch manifest of this uavcov (batch, batch_sha256, hash)");
    if (first.is_null()) first = m;
    if (m["hash"] != first["hash"] || m["batch"] != first["batch"])
      throw std::invalid_argument(d + ": another batch than " + a.merge_dirs.front() + " (" + m["batch"].get<std::string>() + ")");
    manifests.push_back(m);
  }
  // The batch itself, the file the shards ran: its bytes are checked before they are read as
  // a batch, so that a manifest naming another file gets none of it echoed back.
  const std::string file = first["batch"].get<std::string>();
  if (sha256_text(read_file(file, "batch file", kMaxScenarioBytes)) != first["batch_sha256"].get<std::string>())
    throw std::invalid_argument("batch merge: " + file + ", the batch file the shards' batch.json names, is not the file they "
                                "ran (its SHA-256 differs): give the shards of one batch");
  const Batch b = load_batch(file);
  if (b.hash != first["hash"].get<std::string>()) throw std::invalid_argument("the batch file changed since the shards ran: " + b.file);
  std::map<std::string, std::vector<json>> rows;
  std::map<std::string, std::string> from;  // job -> folder
  std::string problems;
  for (const auto& d : a.merge_dirs) {
    bool dropped = false;
    for (auto& [job, rs] : read_rows(d + "/runs.jsonl", b.hash, dropped)) {
      if (rows.count(job)) {
        problems += "\n  job " + job + " is in both " + from[job] + " and " + d;
        continue;
      }
      rows[job] = rs;
      from[job] = d;
    }
  }
  for (const auto& j : b.jobs)
    if (!rows.count(j.id)) problems += "\n  job " + j.id + " (" + j.key + ") is missing";
  if (!problems.empty()) throw std::invalid_argument("batch merge: the shards do not hold every run exactly once:" + problems);
  // The files of trajectory jobs, from the shard that ran each: every one checked before
  // anything is written, so that a refusal leaves no half-merged folder. A batch writes
  // plain files and folders only; a link (to /etc, say) would copy what it points at.
  std::vector<std::pair<fs::path, fs::path>> copies;
  for (const auto& j : b.jobs) {
    if (b.kind(j).mode != "trajectory") continue;
    const fs::path src = fs::path(from[j.id]) / files_of(j), dst = fs::path(a.out) / files_of(j);
    std::error_code ec;
    const auto st = fs::symlink_status(src, ec);
    if (ec || !fs::is_directory(st))
      throw std::invalid_argument("batch merge: " + src.string() + " (the files of job " + j.id + ") is missing or not a folder");
    for (fs::recursive_directory_iterator it(src, fs::directory_options::none, ec), end; !ec && it != end; it.increment(ec)) {
      const auto est = it->symlink_status(ec);
      if (fs::is_symlink(est))
        throw std::invalid_argument("batch merge: " + it->path().string() + " is a symbolic link (to " +
                                    fs::read_symlink(it->path(), ec).string() + "): a batch's files are plain files");
      if (!fs::is_regular_file(est) && !fs::is_directory(est))
        throw std::invalid_argument("batch merge: " + it->path().string() + " is not a plain file or folder");
    }
    if (ec) throw std::invalid_argument("batch merge: cannot read " + src.string() + ": " + ec.message());
    std::error_code same;
    if (!fs::equivalent(src, dst, same)) copies.emplace_back(src, dst);
  }
  check_writable_folder(a.out, "--out");
  for (const auto& [src, dst] : copies) {
    fs::create_directories(dst);
    fs::copy(src, dst, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  }
  std::string text;
  std::vector<json> all;
  for (const auto& j : b.jobs)
    for (const auto& r : rows[j.id]) {
      text += r.dump() + "\n";
      all.push_back(r);
    }
  write_file_atomic(a.out + "/runs.jsonl", text);
  json m = batch_manifest(b, 1, 1);
  write_file_atomic(a.out + "/batch.json", m.dump(1) + "\n");
  write_outputs(a.out, b, all);
  const bool compared = write_comparisons(a.out, b);
  std::fprintf(stderr, "batch merge: %zu jobs, %zu rows from %zu shards into %s\n", b.jobs.size(), all.size(), a.merge_dirs.size(),
               a.out.c_str());
  return compared ? 0 : 1;
}

bool row_check_ok(const std::string& batch_hash, const json& row) {
  return row.contains("check") && row["check"].is_string() && row["check"].get<std::string>() == row_check(batch_hash, row);
}

}  // namespace uavcov::cli
