// `uavcov compare`: paired comparisons of methods over the initial conditions two batch
// folders (or one) share (docs/batches.md, "Paired comparisons"). A pair is two rows whose
// initial condition is the same: the UAVs' start positions, drawn from the row's scenario,
// seed and initial-condition index, equal bit for bit (and the same area). Rows are verified
// against their batch's checks; nothing is paired that is not the same start.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "batch.h"
#include "commands.h"
#include "uavcov/decision.h"
#include "uavcov/eval.h"
#include "uavcov/rng.h"
#include "uavcov/stats.h"

#ifndef UAVCOV_SOURCE_DIR
#define UAVCOV_SOURCE_DIR "."
#endif

namespace uavcov::cli {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct Row {
  std::string where;  // DIR/runs.jsonl:LINE
  std::string algo, kind, part, build;
  std::map<std::string, std::string> values;  // every contract key of its scenario, and algo, kind, part
  std::string ic;                              // the initial condition: a hash of the start positions and area
  std::string ic_text;                         // "seed S, initial condition K"
  double T = 0;
  bool covered = true;
};

struct Side {
  std::string dir, selection;
  std::vector<Row> rows;
  int unchecked = 0;  // rows without a check (a build before rows had checks)
  std::set<std::string> builds;
};

}  // namespace

// "k=v,k=v" -> pairs; throws naming the text.
std::vector<std::pair<std::string, std::string>> parse_selection(const std::string& text, const std::string& what) {
  std::vector<std::pair<std::string, std::string>> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    const auto eq = item.find('=');
    if (item.empty() || eq == std::string::npos || eq == 0)
      throw std::invalid_argument(what + ": '" + item + "' is not KEY=VALUE (e.g. algo=miq,kind=trained,comm.radius=50)");
    out.emplace_back(item.substr(0, eq), item.substr(eq + 1));
  }
  return out;
}

namespace {

bool same_value(const std::string& a, const std::string& b) {
  if (a == b) return true;
  char* ea = nullptr;
  char* eb = nullptr;
  const double x = std::strtod(a.c_str(), &ea), y = std::strtod(b.c_str(), &eb);
  return !a.empty() && !b.empty() && *ea == '\0' && *eb == '\0' && x == y;
}

std::string ic_of(const Scenario& s, std::uint64_t seed, std::uint64_t init) {
  std::uint64_t h = 0x1c0000ULL;
  auto mix = [&h](double d) {
    std::uint64_t b;
    std::memcpy(&b, &d, sizeof b);
    h = splitmix64(h ^ b);
  };
  mix(s.area.width);
  mix(s.area.height);
  for (const Vec2& p : initial_positions(s, seed, init)) {
    mix(p.x());
    mix(p.y());
  }
  // Fixed starts (agents.initial_positions): the runs of one start differ in their run seed,
  // which the index draws (a trained run's learners), so the index is part of the condition.
  if (!s.agents.initial_positions.empty()) h = splitmix64(h ^ init);
  return fmt::format("{:016x}", h);
}

// Where the batch file a folder names is: as given (from where the batch ran), else in this
// source tree.
fs::path batch_file(const std::string& dir, const std::string& named) {
  for (const fs::path& p : {fs::path(named), fs::path(UAVCOV_SOURCE_DIR) / named})
    if (fs::is_regular_file(p)) return p;
  throw std::invalid_argument(dir + "/batch.json: its batch file '" + named +
                              "' is not found (from here or in the source tree): the rows' scenarios cannot be read");
}

Side load_side(const std::string& spec) {
  Side side;
  // DIR or DIR:SELECTION (a folder name may hold ':' only before the selection's '=').
  const auto colon = spec.find(':');
  side.dir = colon == std::string::npos ? spec : spec.substr(0, colon);
  side.selection = colon == std::string::npos ? "" : spec.substr(colon + 1);
  const auto selection = parse_selection(side.selection, spec);
  const fs::path manifest = fs::path(side.dir) / "batch.json", rows = fs::path(side.dir) / "runs.jsonl";
  if (!fs::is_directory(side.dir)) throw std::invalid_argument(side.dir + ": not a folder (give a batch's --out folder)");
  if (!fs::is_regular_file(manifest) || !fs::is_regular_file(rows))
    throw std::invalid_argument(side.dir + ": not a batch's results folder (no batch.json and runs.jsonl)");
  json m;
  try {
    std::ifstream in(manifest);
    m = json::parse(in);
  } catch (const std::exception& e) {
    throw std::invalid_argument(manifest.string() + ": not JSON (" + e.what() + ")");
  }
  if (!m.contains("hash") || !m["hash"].is_string() || !m.contains("batch") || !m["batch"].is_string() ||
      !m.contains("kinds") || !m["kinds"].is_array())
    throw std::invalid_argument(manifest.string() + ": not a batch manifest (hash, batch, kinds)");
  const std::string hash = m["hash"].get<std::string>();
  const fs::path bfile = batch_file(side.dir, m["batch"].get<std::string>());
  std::map<std::string, std::string> base_of;  // part -> its base scenario, resolved
  for (const json& k : m["kinds"]) base_of[k.value("part", "")] = (bfile.parent_path() / k.value("base", "")).string();
  std::map<std::string, Scenario> scenarios;  // base + overrides -> the scenario
  std::ifstream in(rows);
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    if (line.empty()) continue;
    const std::string where = rows.string() + ":" + std::to_string(line_no);
    json r;
    try {
      r = json::parse(line);
    } catch (const std::exception&) {
      throw std::invalid_argument(where + ": not a JSON row (a torn line: finish the batch by running it again)");
    }
    if (r.contains("check")) {
      if (!row_check_ok(hash, r))
        throw std::invalid_argument(where + ": the row does not match its check (edited since the batch wrote it)");
    } else {
      ++side.unchecked;
    }
    const std::string mode = r.value("mode", "");
    if (mode == "curve") continue;  // a convergence run: no initial condition's result
    if (!r.contains("T") || !r["T"].is_number() || !r.contains("init") || !r["init"].is_number_unsigned() ||
        !r.contains("algo") || !r["algo"].is_string())
      throw std::invalid_argument(where + ": a row without T, init or algo (not a batch row)");
    Row row;
    row.where = where;
    row.algo = r["algo"].get<std::string>();
    row.part = r.value("part", "");
    row.build = r.value("build", "");
    bool learner = true;
    try {
      learner = learns(parse_algorithm(row.algo));
    } catch (const ScenarioError& e) {
      throw std::invalid_argument(where + ": " + e.what());
    }
    row.kind = mode == "train" || (mode == "trajectory" && learner) ? "trained" : learner ? "untrained" : "planned";
    row.T = r["T"].get<double>();
    if (!std::isfinite(row.T)) throw std::invalid_argument(where + ": T is not a number");
    row.covered = !r.contains("covered") || !r["covered"].is_boolean() || r["covered"].get<bool>();
    std::vector<std::string> sets;
    for (const char* k : {"overrides", "adjusted"})
      if (r.contains(k) && r[k].is_object())
        for (const auto& [key, v] : r[k].items()) sets.push_back(key + "=" + (v.is_string() ? v.get<std::string>() : v.dump()));
    if (r.contains("seed") && r["seed"].is_number_unsigned()) sets.push_back("seed=" + std::to_string(r["seed"].get<std::uint64_t>()));
    auto base = base_of.find(row.part);
    if (base == base_of.end()) throw std::invalid_argument(where + ": part '" + row.part + "' is not in " + manifest.string());
    std::string key = base->second;
    for (const auto& x : sets) key += "\n" + x;
    auto sc = scenarios.find(key);
    if (sc == scenarios.end()) {
      try {
        sc = scenarios.emplace(key, load_scenario(base->second, sets)).first;
      } catch (const ScenarioError& e) {
        throw std::invalid_argument(where + ": its scenario cannot be read: " + e.what());
      }
    }
    const Scenario& s = sc->second;
    for (const std::string& kv : contract_values(s)) {
      const auto eq = kv.find('=');
      row.values[kv.substr(0, eq)] = kv.substr(eq + 1);
    }
    row.values["algo"] = row.algo;
    row.values["kind"] = row.kind;
    row.values["part"] = row.part;
    const std::uint64_t init = r["init"].get<std::uint64_t>();
    row.ic = ic_of(s, s.seed, init);
    row.ic_text = "seed " + std::to_string(s.seed) + ", initial condition " + std::to_string(init);
    bool keep = true;
    for (const auto& [k, v] : selection) {
      auto it = row.values.find(k);
      if (it == row.values.end())
        throw std::invalid_argument(spec + ": '" + k + "' is no key of the rows (algo, kind, part or a scenario key: uavcov keys)");
      keep = keep && same_value(it->second, v);
    }
    if (!keep) continue;
    side.builds.insert(row.build);
    side.rows.push_back(std::move(row));
  }
  if (side.rows.empty())
    throw std::invalid_argument(spec + ": no row " + (side.selection.empty() ? "" : "matches '" + side.selection + "'"));
  return side;
}

std::string group_of(const Row& r, const std::vector<std::string>& by) {
  std::string g;
  for (const auto& k : by) {
    auto it = r.values.find(k);
    if (it == r.values.end()) throw std::invalid_argument("--by " + k + ": no such key of the rows (algo, kind, part or a scenario key)");
    g += (g.empty() ? "" : ", ") + k + "=" + it->second;
  }
  return g;
}

// The keys (algo, kind, part, scenario keys) whose values differ among `rows`, but `by`.
std::vector<std::string> varying(const std::vector<const Row*>& rows, const std::vector<std::string>& by) {
  std::vector<std::string> out;
  if (rows.empty()) return out;
  for (const auto& [k, v] : rows.front()->values) {
    if (k == "seed" || std::find(by.begin(), by.end(), k) != by.end()) continue;
    for (const Row* r : rows) {
      auto it = r->values.find(k);
      if (it == r->values.end() || it->second != v) {
        out.push_back(k);
        break;
      }
    }
  }
  return out;
}

std::string method_of(const Row& r, const std::vector<std::string>& keys) {
  std::string m = r.kind == "planned" ? r.algo : r.kind + " " + r.algo;
  for (const auto& k : keys)
    if (k != "algo" && k != "kind") m += ", " + k + "=" + r.values.at(k);
  return m;
}

// A side's rows by group and initial condition, one method only: two rows of one group and
// initial condition are refused, naming what tells them apart.
std::map<std::string, std::map<std::string, const Row*>> by_group(const Side& side, const std::vector<const Row*>& rows,
                                                                   const std::vector<std::string>& by) {
  std::map<std::string, std::map<std::string, const Row*>> out;
  for (const Row* r : rows) {
    auto [it, fresh] = out[group_of(*r, by)].emplace(r->ic, r);
    if (fresh) continue;
    const std::vector<std::string> diff = varying({it->second, r}, by);
    std::string keys;
    for (const auto& k : diff) keys += (keys.empty() ? "" : ", ") + k + " (" + it->second->values.at(k) + ", " + r->values.at(k) + ")";
    throw std::invalid_argument(side.dir + (side.selection.empty() ? "" : ":" + side.selection) + " holds two rows of " +
                                (by.empty() ? std::string("its one group") : group_of(*r, by)) + " at " + r->ic_text + " (" +
                                it->second->where + ", " + r->where + ")" +
                                (keys.empty() ? std::string(": the same method twice") : ": they differ in " + keys) +
                                "; select one (" + side.dir + ":KEY=VALUE) or add the key to --by");
  }
  return out;
}

struct Result {
  std::string group, a, b;
  PairedStats st;
  int only_a = 0, only_b = 0, uncovered_a = 0, uncovered_b = 0;
};

// `a_keys`, `b_keys`: what names each side's method in a group (method_of its first row).
std::vector<Result> pair_up(const std::vector<std::string>& a_keys, const std::map<std::string, std::map<std::string, const Row*>>& A,
                            const std::vector<std::string>& b_keys, const std::map<std::string, std::map<std::string, const Row*>>& B,
                            int resamples) {
  std::vector<Result> out;
  for (const auto& [g, rows_a] : A) {
    auto gb = B.find(g);
    if (gb == B.end()) continue;
    Result res;
    res.group = g;
    res.a = method_of(*rows_a.begin()->second, a_keys);
    res.b = method_of(*gb->second.begin()->second, b_keys);
    std::vector<double> ta, tb;
    for (const auto& [ic, ra] : rows_a) {
      auto rb = gb->second.find(ic);
      if (rb == gb->second.end()) {
        ++res.only_a;
        continue;
      }
      ta.push_back(ra->T);
      tb.push_back(rb->second->T);
      res.uncovered_a += !ra->covered;
      res.uncovered_b += !rb->second->covered;
    }
    for (const auto& [ic, rb] : gb->second) res.only_b += !rows_a.count(ic);
    if (ta.empty()) continue;
    res.st = paired_stats(ta, tb, resamples);
    out.push_back(res);
  }
  return out;
}

std::string p_text(double p) { return p < 1e-4 ? fmt::format("{:.1e}", p) : fmt::format("{:.4f}", p); }

}  // namespace

nlohmann::json compare_report(const CompareArgs& a) {
  if (a.sides.empty() || a.sides.size() > 2) throw std::invalid_argument("compare: give DIR_A DIR_B, or one DIR with --against");
  if (a.sides.size() == 1 && a.against.empty())
    throw std::invalid_argument("compare: one folder needs --against SELECTION (the method every other one is compared with)");
  if (a.sides.size() == 2 && !a.against.empty()) throw std::invalid_argument("compare: --against takes one folder, not two");
  std::vector<Result> results;
  std::vector<Side> sides;
  if (a.sides.size() == 2) {
    sides.push_back(load_side(a.sides[0]));
    sides.push_back(load_side(a.sides[1]));
    std::vector<const Row*> ra, rb;
    for (const Row& r : sides[0].rows) ra.push_back(&r);
    for (const Row& r : sides[1].rows) rb.push_back(&r);
    const auto A = by_group(sides[0], ra, a.by), B = by_group(sides[1], rb, a.by);
    // Each side's method is named by what tells the two sides apart (the --by keys aside).
    std::vector<const Row*> both = ra;
    both.insert(both.end(), rb.begin(), rb.end());
    const std::vector<std::string> keys = varying(both, a.by);
    results = pair_up(keys, A, keys, B, a.resamples);
  } else {
    sides.push_back(load_side(a.sides[0]));
    Side ref = load_side(a.sides[0] + ":" + a.against);
    std::set<std::string> ref_where;
    std::vector<const Row*> rr, others;
    for (const Row& r : ref.rows) {
      rr.push_back(&r);
      ref_where.insert(r.where);
    }
    for (const Row& r : sides[0].rows)
      if (!ref_where.count(r.where)) others.push_back(&r);
    const auto R = by_group(ref, rr, a.by);
    // The other methods, told apart by what varies among them.
    const std::vector<std::string> keys = varying(others, a.by);
    std::map<std::string, std::vector<const Row*>> methods;
    for (const Row* r : others) methods[method_of(*r, keys)].push_back(r);
    for (const auto& [name, rows] : methods) {
      const auto M = by_group(sides[0], rows, a.by);
      for (auto& x : pair_up(keys, M, {}, R, a.resamples)) results.push_back(x);
    }
    sides.push_back(ref);
  }
  if (results.empty()) throw std::invalid_argument("compare: the two sides share no initial condition (the same start positions)");
  std::set<std::string> builds;
  int unchecked = 0;
  for (const Side& s : sides) {
    builds.insert(s.builds.begin(), s.builds.end());
    unchecked += s.unchecked;
  }
  json out = json::array();
  for (const Result& r : results)
    out.push_back({{"group", r.group}, {"a", r.a}, {"b", r.b}, {"n", r.st.n}, {"T_a", r.st.mean_a}, {"T_b", r.st.mean_b},
                   {"mean_diff", r.st.mean_diff}, {"ci95", {r.st.ci_low, r.st.ci_high}}, {"p_wilcoxon", r.st.p_wilcoxon},
                   {"p_exact", r.st.exact}, {"wins", r.st.wins}, {"ties", r.st.ties}, {"losses", r.st.losses},
                   {"unpaired_a", r.only_a}, {"unpaired_b", r.only_b}, {"uncovered_a", r.uncovered_a},
                   {"uncovered_b", r.uncovered_b}});
  return {{"comparisons", out}, {"builds", builds}, {"unchecked_rows", unchecked}, {"resamples", a.resamples}, {"by", a.by}};
}

std::string compare_text(const nlohmann::json& j, bool md) {
  std::string o;
  const std::vector<std::string> by = j["by"];
  if (md) {
    o += fmt::format("| {} | A | B | n | T̄ A (s) | T̄ B (s) | A − B (s) | 95 % CI (bootstrap) | Wilcoxon p | A wins / ties / losses |\n",
                     by.empty() ? std::string("group") : fmt::format("{}", fmt::join(by, ", ")));
    o += "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  } else {
    o += fmt::format("{:<24} {:<30} {:<30} {:>4} {:>8} {:>8} {:>8} {:>20} {:>10} {:>10}\n", "group", "A", "B", "n", "T A", "T B",
                     "A-B", "95% CI (bootstrap)", "Wilcoxon p", "W/T/L");
  }
  for (const auto& r : j["comparisons"]) {
    const std::string ci = fmt::format("[{:.2f}, {:.2f}]", r["ci95"][0].get<double>(), r["ci95"][1].get<double>());
    const std::string wtl = fmt::format("{}/{}/{}", r["wins"].get<int>(), r["ties"].get<int>(), r["losses"].get<int>());
    const std::string g = r["group"], ra = r["a"], rb = r["b"];
    const int n = r["n"];
    const double ta = r["T_a"], tb = r["T_b"], d = r["mean_diff"];
    const std::string p = p_text(r["p_wilcoxon"].get<double>());
    if (md)
      o += fmt::format("| {} | {} | {} | {} | {:.2f} | {:.2f} | {:+.2f} | {} | {} | {} |\n", g, ra, rb, n, ta, tb, d, ci, p, wtl);
    else
      o += fmt::format("{:<24} {:<30} {:<30} {:>4} {:>8.2f} {:>8.2f} {:>+8.2f} {:>20} {:>10} {:>10}\n", g, ra, rb, n, ta, tb, d, ci, p,
                       wtl);
  }
  // What the figures rest on, said rather than implied.
  if (md) o += "\n";
  for (const auto& r : j["comparisons"]) {
    const std::string g = r["group"].get<std::string>().empty() ? std::string("all") : r["group"].get<std::string>();
    if (r["unpaired_a"].get<int>() || r["unpaired_b"].get<int>())
      o += fmt::format("{}{}: {} of A's and {} of B's initial conditions have no partner and are left out\n", md ? "- " : "", g,
                       r["unpaired_a"].get<int>(), r["unpaired_b"].get<int>());
    if (r["uncovered_a"].get<int>() || r["uncovered_b"].get<int>())
      o += fmt::format("{}{}: {} of A's and {} of B's paired runs did not cover the area (their T is the time-out)\n", md ? "- " : "",
                       g, r["uncovered_a"].get<int>(), r["uncovered_b"].get<int>());
  }
  if (j["builds"].size() > 1) {
    o += fmt::format("{}the rows were made by {} builds:", md ? "- " : "", j["builds"].size());
    for (const auto& b : j["builds"]) o += " '" + b.get<std::string>() + "'";
    o += "\n";
  }
  if (j["unchecked_rows"].get<int>() > 0)
    o += fmt::format("{}{} rows carry no check (written by a build before rows had checks): not verified\n", md ? "- " : "",
                     j["unchecked_rows"].get<int>());
  return o;
}

int run_compare(const Common& c, const CompareArgs& a) {
  (void)c;
  json j = compare_report(a);
  if (a.json) {
    j.erase("by");
    std::cout << j.dump(2) << "\n";
    return proc::kExitOk;
  }
  std::cout << compare_text(j, a.markdown);
  return proc::kExitOk;
}

}  // namespace uavcov::cli
