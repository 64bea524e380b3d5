#include "batch.h"

#include <fcntl.h>
#include <poll.h>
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
  if (!root.IsMap()) throw ScenarioError(file + ": a batch file is a map (base, mode, runner, algos, seeds, inits, set, grid, zip)");
  static const std::set<std::string> allowed = {"base", "mode", "runner", "algos", "seeds", "inits", "episodes", "set", "grid", "zip"};
  for (const auto& kv : root) {
    const std::string k = kv.first.Scalar();
    if (!allowed.count(k))
      bad(file, kv.first, k, "unknown key (allowed: base, mode, runner, algos, seeds, inits, episodes, set, grid, zip)");
  }
  if (!root["base"] || !root["base"].IsScalar()) throw ScenarioError(file + ": key 'base': the base scenario file is required");
  b.base = root["base"].Scalar();
  b.base_path = (fs::path(file).parent_path() / b.base).lexically_normal().string();
  if (b.base_path.empty() || fs::path(b.base).is_absolute()) b.base_path = b.base;
  if (root["mode"]) {
    b.mode = root["mode"].Scalar();
    if (b.mode != "episodes" && b.mode != "train" && b.mode != "curve")
      bad(file, root["mode"], "mode", "'" + b.mode + "' (allowed: episodes, train, curve)");
  }
  if (root["runner"]) {
    b.runner = root["runner"].Scalar();
    if (b.runner != "inprocess" && b.runner != "fleet")
      bad(file, root["runner"], "runner", "'" + b.runner + "' (allowed: inprocess, fleet)");
  }
  auto count = [&](const char* key, long lo, long hi) -> long {
    const YAML::Node& n = root[key];
    std::uint64_t v = 0;
    if (!n.IsScalar() || !parse_decimal(n.Scalar(), v) || static_cast<long>(v) < lo || static_cast<long>(v) > hi)
      bad(file, n, key, "'" + flow(n) + "' is not an integer from " + std::to_string(lo) + " to " + std::to_string(hi));
    return static_cast<long>(v);
  };
  if (root["inits"]) b.inits = static_cast<int>(count("inits", 1, 100000));
  if (root["episodes"]) b.episodes = count("episodes", 1, 1000000000);
  if (b.runner == "fleet" && b.mode != "episodes" && b.inits != 1)
    bad(file, root["inits"], "inits", "a fleet trains from one initial condition: inits must be 1 with mode " + b.mode);
  if (b.mode == "curve" && b.inits != 1) bad(file, root["inits"], "inits", "mode curve: one initial condition per job");
  std::vector<std::string> algos = {"miq"};
  if (root["algos"]) {
    algos = scalar_list(file, root["algos"], "algos");
    for (const auto& a : algos)
      if (a != "mcq" && a != "miq") bad(file, root["algos"], "algos", "'" + a + "' (allowed: mcq, miq)");
  }
  std::vector<std::string> seeds;
  if (root["seeds"]) {
    const YAML::Node& n = root["seeds"];
    if (n.IsScalar()) {  // "1-10": a range
      const std::string s = n.Scalar();
      const auto dash = s.find('-');
      std::uint64_t a = 0, z = 0;
      if (dash == std::string::npos || !parse_decimal(s.substr(0, dash), a) || !parse_decimal(s.substr(dash + 1), z) || z < a ||
          z - a > 100000)
        bad(file, n, "seeds", "a list of seeds or a range 'A-B'");
      for (std::uint64_t x = a; x <= z; ++x) seeds.push_back(std::to_string(x));
    } else {
      seeds = scalar_list(file, n, "seeds");
      for (const auto& s : seeds) {
        std::uint64_t v = 0;
        if (!parse_decimal(s, v)) bad(file, n, "seeds", "'" + s + "' is not a decimal seed");
      }
    }
  }
  std::vector<std::pair<std::string, std::string>> fixed;
  std::vector<YAML::Node> fixed_nodes;
  if (root["set"]) {
    if (!root["set"].IsMap()) bad(file, root["set"], "set", "a map of scenario keys to values");
    for (const auto& kv : root["set"]) {
      fixed.emplace_back(kv.first.Scalar(), flow(kv.second));
      fixed_nodes.push_back(kv.first);
    }
  }
  // The grid: a cartesian product of the `grid` lists, times the rows of the `zip` lists.
  std::vector<std::pair<std::string, std::vector<std::string>>> grid, zip;
  std::vector<YAML::Node> grid_nodes, zip_nodes;
  for (const char* section : {"grid", "zip"}) {
    if (!root[section]) continue;
    if (!root[section].IsMap()) bad(file, root[section], section, "a map of scenario keys to lists of values");
    for (const auto& kv : root[section]) {
      auto& dst = std::string(section) == "grid" ? grid : zip;
      dst.emplace_back(kv.first.Scalar(), scalar_list(file, kv.second, std::string(section) + "." + kv.first.Scalar()));
      (std::string(section) == "grid" ? grid_nodes : zip_nodes).push_back(kv.first);
    }
  }
  std::size_t zip_rows = 1;
  for (std::size_t k = 0; k < zip.size(); ++k) {
    if (k == 0) zip_rows = zip[k].second.size();
    if (zip[k].second.size() != zip_rows)
      bad(file, zip_nodes[k], "zip." + zip[k].first,
          std::to_string(zip[k].second.size()) + " values, but zip." + zip[0].first + " has " + std::to_string(zip_rows));
  }
  std::size_t cells = zip_rows;
  for (const auto& g : grid) cells *= g.second.size();
  if (cells * algos.size() * std::max<std::size_t>(1, seeds.size()) > 1000000)
    throw ScenarioError(file + ": more than 1,000,000 jobs");
  std::set<std::string> keys_seen;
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
        j.algo = algo;
        j.sets = sets;
        j.seed = seeds.empty() ? "" : seeds[s];
        j.key = "algo=" + algo;
        for (std::size_t k = fixed.size(); k < sets.size(); ++k) j.key += "|" + sets[k].first + "=" + sets[k].second;
        if (!j.seed.empty()) j.key += "|seed=" + j.seed;
        j.id = hash_hex(j.key);
        if (!keys_seen.insert(j.key).second) throw ScenarioError(file + ": two jobs are the same run: " + j.key);
        b.jobs.push_back(std::move(j));
      }
  }
  // Every job's scenario, loaded as the job will: a wrong key or value is named before any run.
  for (const BatchJob& j : b.jobs) {
    std::vector<std::string> o;
    for (const auto& [k, v] : j.sets) o.push_back(k + "=" + v);
    if (!j.seed.empty()) o.push_back("seed=" + j.seed);
    try {
      load_scenario(b.base_path, o);
    } catch (const ScenarioError& e) {
      // Name the batch file's line of the override at fault when the message names its key.
      const std::string what = e.what();
      auto locate = [&](const std::vector<YAML::Node>& nodes, const std::string& section) -> std::string {
        for (const auto& n : nodes)
          if (what.find("key '" + n.Scalar() + "'") != std::string::npos || what.find("'" + n.Scalar() + "'") != std::string::npos)
            return mark(file, n) + ": " + section + "." + n.Scalar() + ": ";
        return "";
      };
      std::string where = locate(grid_nodes, "grid");
      if (where.empty()) where = locate(zip_nodes, "zip");
      if (where.empty()) where = locate(fixed_nodes, "set");
      if (where.empty()) where = file + ": job " + j.key + ": ";
      throw ScenarioError(where + what);
    }
  }
  std::string all = b.mode + "|" + b.runner + "|" + std::to_string(b.inits) + "|" + std::to_string(b.episodes) + "|" +
                    b.base + "|" + dds::build_id();
  for (const auto& j : b.jobs) all += "\n" + j.key;
  b.hash = hash_hex(all);
  return b;
}

bool in_shard(const BatchJob& j, int i, int n) {
  if (n <= 1) return true;
  return std::stoull(j.id, nullptr, 16) % static_cast<unsigned long long>(n) == static_cast<unsigned long long>(i - 1);
}

namespace {

std::vector<std::string> job_command(const Batch& b, const BatchJob& j) {
  std::vector<std::string> a = {self_exe()};
  if (b.runner == "fleet") {
    a.insert(a.end(), {"launch", b.base_path, "--algo", j.algo});
    if (b.mode == "episodes") a.insert(a.end(), {"--episodes", std::to_string(b.inits)});
    else a.push_back("--train");
    if (b.mode != "episodes" && b.episodes > 0) a.insert(a.end(), {"--train-episodes", std::to_string(b.episodes)});
  } else if (b.mode == "curve") {
    a.insert(a.end(), {"train", "--scenario", b.base_path, "--algo", j.algo});
    if (b.episodes > 0) a.insert(a.end(), {"--episodes", std::to_string(b.episodes)});
  } else {
    a.insert(a.end(), {"eval", "--scenario", b.base_path, "--algo", j.algo, "--inits", std::to_string(b.inits)});
    if (b.mode == "train") a.push_back("--trained");
    if (b.mode == "train" && b.episodes > 0) a.insert(a.end(), {"--episodes", std::to_string(b.episodes)});
  }
  for (const auto& [k, v] : j.sets) a.insert(a.end(), {"--set", k + "=" + v});
  if (!j.seed.empty()) a.insert(a.end(), {"--seed", j.seed});
  a.push_back("--json");
  return a;
}

double num(const json& j, const char* k, double def = std::nan("")) {
  return j.contains(k) && j[k].is_number() ? j[k].get<double>() : def;
}

// The tidy rows of one finished job: one per initial condition (one for a curve).
std::vector<json> rows_of(const Batch& b, const BatchJob& j, const json& r, double wall_s) {
  json base = {{"job", j.id}, {"mode", b.mode}, {"runner", b.runner}, {"algo", j.algo}, {"build", dds::build_id()},
               {"scenario_hash", r.contains("scenario") && r["scenario"].contains("hash") ? r["scenario"]["hash"] : json()}};
  json over = json::object();
  for (const auto& [k, v] : j.sets) over[k] = v;
  base["overrides"] = over;
  base["seed"] = j.seed.empty() ? json() : json(std::stoull(j.seed));
  std::vector<json> rows;
  if (b.mode == "curve" || (b.runner == "fleet" && b.mode == "train")) {
    json row = base;
    row["init"] = 0;
    const json& fin = r.contains("final") ? r["final"] : json::object();
    row["T"] = num(fin, "T");
    row["covered"] = fin.contains("covered") ? fin["covered"] : json();
    row["min_separation"] = num(fin, "min_separation");
    row["T_untrained"] = r.contains("untrained") ? num(r["untrained"], "T") : std::nan("");
    row["episodes"] = r.contains("history") ? json(r["history"].size()) : json();
    if (b.mode == "curve") row["history"] = r.contains("history") ? r["history"] : json::array();
    rows.push_back(row);
  } else {
    const json& runs = r.at("runs");
    for (std::size_t k = 0; k < runs.size(); ++k) {
      json row = base;
      row["init"] = k;
      const json& x = runs[k];
      if (b.mode == "train") {
        row["T"] = num(x, "T_trained");
        row["T_untrained"] = num(x, "T_untrained");
        row["episodes"] = x.contains("episodes") ? x["episodes"] : json();
        row["covered"] = json();
        row["min_separation"] = json();
      } else {
        row["T"] = num(x, "T");
        row["covered"] = x.contains("covered") ? x["covered"] : json();
        row["min_separation"] = num(x, "min_separation");
        row["episodes"] = 1;
      }
      rows.push_back(row);
    }
  }
  for (auto& row : rows) {
    row["of"] = rows.size();
    row["wall_s"] = wall_s / static_cast<double>(rows.size());
  }
  return rows;
}

// runs.jsonl as it stands: the rows of complete jobs (a job's rows are written in one write;
// a torn last line or a job with fewer rows than it announces is dropped and run again).
std::map<std::string, std::vector<json>> read_rows(const std::string& path, bool& dropped) {
  std::map<std::string, std::vector<json>> by_job;
  dropped = false;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    try {
      json r = json::parse(line);
      by_job[r.at("job").get<std::string>()].push_back(std::move(r));
    } catch (const std::exception&) {
      dropped = true;  // a torn row
    }
  }
  for (auto it = by_job.begin(); it != by_job.end();) {
    if (it->second.empty() || it->second.size() != it->second.front().value("of", std::size_t{0})) {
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

// The grid cell of a row: its algorithm and overrides (seeds and inits are pooled).
std::string cell_of(const json& r) {
  std::string c = "algo=" + r["algo"].get<std::string>();
  for (const auto& [k, v] : r["overrides"].items()) c += "|" + k + "=" + v.get<std::string>();
  return c;
}

void write_outputs(const std::string& dir, const Batch& b, const std::vector<json>& rows) {
  std::vector<std::string> keys;
  for (const auto& j : b.jobs)
    for (const auto& [k, v] : j.sets)
      if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
  // runs.csv: the rows of runs.jsonl, one column per override.
  std::string csv = "job,algo";
  for (const auto& k : keys) csv += "," + csv_cell(json(k));
  csv += ",seed,init,T,covered,min_separation,T_untrained,episodes,scenario_hash,build,wall_s\n";
  for (const auto& r : rows) {
    csv += csv_cell(r["job"]) + "," + csv_cell(r["algo"]);
    for (const auto& k : keys) csv += "," + (r["overrides"].contains(k) ? csv_cell(r["overrides"][k]) : std::string());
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
  std::string s = "algo";
  for (const auto& k : keys) s += "," + csv_cell(json(k));
  s += ",n,T_mean,T_var,ci95_low,ci95_high,covered_fraction,min_separation\n";
  std::string md = "| algo |";
  for (const auto& k : keys) md += " " + k + " |";
  md += " n | T̄ (s) | s² | 95 % CI of T̄ | covered | min separation (m) |\n|---|";
  for (std::size_t k = 0; k < keys.size(); ++k) md += "---|";
  md += "---|---|---|---|---|---|\n";
  json summary = json::array();
  for (const auto& c : order) {
    const auto& rs = cells[c];
    std::vector<double> T;
    int covered = 0, known = 0;
    double sep = std::numeric_limits<double>::infinity();
    for (const json* r : rs) {
      T.push_back((*r)["T"].get<double>());
      if ((*r)["covered"].is_boolean()) {
        ++known;
        covered += (*r)["covered"].get<bool>() ? 1 : 0;
      }
      if ((*r)["min_separation"].is_number()) sep = std::min(sep, (*r)["min_separation"].get<double>());
    }
    double mean = 0, var = 0;
    mean_and_variance(T, mean, var);
    const double half = T.size() > 1 ? 1.96 * std::sqrt(var / static_cast<double>(T.size())) : 0.0;
    const json& first = *rs.front();
    s += csv_cell(first["algo"]);
    md += "| " + first["algo"].get<std::string>() + " |";
    json row = {{"algo", first["algo"]}, {"overrides", first["overrides"]}, {"n", T.size()}, {"T_mean", mean}, {"T_var", var},
                {"ci95", {mean - half, mean + half}}};
    for (const auto& k : keys) {
      const std::string v = first["overrides"].contains(k) ? first["overrides"][k].get<std::string>() : "";
      s += "," + csv_cell(json(v));
      md += " " + v + " |";
    }
    char b[256];
    std::snprintf(b, sizeof b, ",%zu,%.17g,%.17g,%.17g,%.17g", T.size(), mean, var, mean - half, mean + half);
    s += b;
    s += "," + (known ? csv_cell(json(static_cast<double>(covered) / known)) : std::string()) + "," +
         (std::isfinite(sep) ? csv_cell(json(sep)) : std::string()) + "\n";
    std::snprintf(b, sizeof b, " %zu | %.2f | %.1f | %.2f – %.2f |", T.size(), mean, var, mean - half, mean + half);
    md += b;
    md += known ? " " + std::to_string(static_cast<int>(std::lround(100.0 * covered / known))) + " % |" : " |";
    if (std::isfinite(sep)) {
      std::snprintf(b, sizeof b, " %.2f |\n", sep);
      md += b;
    } else {
      md += " |\n";
    }
    row["covered_fraction"] = known ? json(static_cast<double>(covered) / known) : json();
    row["min_separation"] = std::isfinite(sep) ? json(sep) : json();
    summary.push_back(row);
  }
  write_file_atomic(dir + "/summary.csv", s);
  write_file_atomic(dir + "/summary.md", md);
  write_file_atomic(dir + "/summary.json", summary.dump(1) + "\n");
}

json batch_manifest(const Batch& b, int si, int sn) {
  json jobs = json::array();
  for (const auto& j : b.jobs) jobs.push_back({{"id", j.id}, {"key", j.key}});
  return {{"batch", b.file}, {"hash", b.hash}, {"mode", b.mode}, {"runner", b.runner}, {"inits", b.inits},
          {"shard", std::to_string(si) + "/" + std::to_string(sn)}, {"jobs", jobs}};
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
  auto done = read_rows(rows_path, dropped);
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
      int p[2];
      if (::pipe2(p, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
      const std::string log = a.out + "/logs/" + j.id + ".log";
      const std::vector<std::string> cmd = job_command(b, j);
      const pid_t pid = ::fork();
      if (pid == 0) {
        ::dup2(p[1], 1);
        const int lf = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (lf >= 0) ::dup2(lf, 2);
        std::vector<char*> argv;
        for (const auto& x : cmd) argv.push_back(const_cast<char*>(x.c_str()));
        argv.push_back(nullptr);
        ::execv(argv[0], argv.data());
        ::_exit(127);
      }
      ::close(p[1]);
      running.push_back({pid, p[0], "", todo[next], std::chrono::steady_clock::now()});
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
      running.erase(running.begin() + static_cast<long>(k));
    }
  }
  ::close(fd);
  if (tty && !todo.empty()) std::fprintf(stderr, "\n");
  std::vector<json> rows;
  for (const auto& j : b.jobs)
    if (done.count(j.id) && in_shard(j, a.shard_i, a.shard_n))
      for (const auto& r : done[j.id]) rows.push_back(r);
  write_outputs(a.out, b, rows);
  std::fprintf(stderr, "batch: %zu rows of %zu jobs in %s (runs.jsonl, runs.csv, summary.csv, summary.md)%s\n", rows.size(),
               mine - failed, a.out.c_str(), failed ? "; failed jobs run again when the command is repeated" : "");
  return failed ? 1 : 0;
}

int run_batch_merge(const BatchArgs& a) {
  if (a.merge_dirs.empty()) throw std::invalid_argument("batch merge: give the shard folders");
  json first;
  std::map<std::string, std::vector<json>> rows;
  std::map<std::string, std::string> from;  // job -> folder
  std::string problems;
  for (const auto& d : a.merge_dirs) {
    const json m = json::parse(read_file(d + "/batch.json", "batch manifest", 64u << 20));
    if (first.is_null()) first = m;
    if (m.value("hash", "") != first.value("hash", ""))
      throw std::invalid_argument(d + ": another batch than " + a.merge_dirs.front() + " (" + m.value("batch", "?") + ")");
    bool dropped = false;
    for (auto& [job, rs] : read_rows(d + "/runs.jsonl", dropped)) {
      if (rows.count(job)) {
        problems += "\n  job " + job + " is in both " + from[job] + " and " + d;
        continue;
      }
      rows[job] = rs;
      from[job] = d;
    }
  }
  // The batch itself, from the first shard's file (same hash: same jobs).
  const Batch b = load_batch(first.value("batch", ""));
  if (b.hash != first.value("hash", "")) throw std::invalid_argument("the batch file changed since the shards ran: " + b.file);
  for (const auto& j : b.jobs)
    if (!rows.count(j.id)) problems += "\n  job " + j.id + " (" + j.key + ") is missing";
  if (!problems.empty()) throw std::invalid_argument("batch merge: the shards do not hold every run exactly once:" + problems);
  check_writable_folder(a.out, "--out");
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
  std::fprintf(stderr, "batch merge: %zu jobs, %zu rows from %zu shards into %s\n", b.jobs.size(), all.size(), a.merge_dirs.size(),
               a.out.c_str());
  return 0;
}

}  // namespace uavcov::cli
