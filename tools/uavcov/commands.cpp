#include "commands.h"

#include <cstdio>
#include <iostream>

#include "uavcov/engine.h"
#include "uavcov/eval.h"
#include "uavcov/report.h"

namespace uavcov::cli {

const CLI::Validator kDecimal(
    [](std::string& v) {
      std::uint64_t x = 0;
      return parse_decimal(v, x) ? std::string() : "'" + v + "' is not a decimal count (0, 1, 2, ...; no sign, no leading zero)";
    },
    "DECIMAL");

void add_common(CLI::App* app, Common& c) {
  app->add_option("--scenario", c.scenario, "scenario YAML file (default: the thesis' settings)");
  app->add_option("--seed", c.seed, "run seed, decimal (overrides the scenario's `seed`)")->check(kDecimal);
  app->add_option("--set", c.sets, "KEY=VALUE override of any scenario key (repeatable)")->take_all();
  app->add_flag("--json", c.json, "print one JSON object on stdout");
  app->add_option("--log-level", c.log.level, "trace | debug | info | warn | error | off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  app->add_option("--log-file", c.log.file, "also write the log to this file (stderr then gets warnings and errors)");
}

Scenario Common::load() const {
  std::vector<std::string> all = sets;
  if (!seed.empty()) all.push_back("seed=" + seed);
  return load_scenario(scenario, all);
}

void write_episode_files(const std::string& dir, const EpisodeResult& r, const Scenario& s, nlohmann::json& j) {
  const std::string traj = dir + "/trajectory.csv", cov = dir + "/coverage.csv", res = dir + "/episode.json";
  j["files"] = {{"trajectory", traj}, {"coverage", cov}, {"result", res}};
  write_file_atomic(traj, trajectory_csv(r, s.motion.dt));
  write_file_atomic(cov, coverage_csv(r, s.motion.dt, s.area.width * s.area.height));
  write_file_atomic(res, j.dump(2) + "\n");
}

int run_episode(const Common& c, const std::string& algo_name, std::uint64_t init, const std::string& out_dir) {
  const Scenario s = c.load();
  const Algorithm algo = parse_algorithm(algo_name);
  Engine engine(s, algo);
  EpisodeOptions opt;
  opt.trajectory = opt.coverage_curve = !out_dir.empty();
  const EpisodeResult r = engine.run(initial_positions(s, s.seed, init), opt);

  nlohmann::json j = episode_json(r, engine.grid());
  j["algo"] = algorithm_name(algo);
  j["init"] = init;
  j["scenario"] = scenario_json(s, c.scenario);
  if (!out_dir.empty()) write_episode_files(out_dir, r, s, j);
  if (c.json) {
    std::cout << j.dump() << std::endl;
  } else {
    std::printf("T = %.2f s (%s), T_min = %.2f s, %d x %d gamma map, %d ticks, min separation %.2f m, hash %s\n",
                r.T, r.covered ? "area covered" : "TIME-OUT, area not covered", r.T_min, engine.grid().rows(),
                engine.grid().cols(), r.ticks, r.min_separation, hex64(r.hash).c_str());
    if (!out_dir.empty()) std::printf("wrote %s/{trajectory.csv,coverage.csv,episode.json}\n", out_dir.c_str());
  }
  return 0;
}

int run_eval(const Common& c, const std::string& algo_name, int inits) {
  const Scenario s = c.load();
  const Algorithm algo = parse_algorithm(algo_name);
  Engine engine(s, algo);
  const EvalResult e = evaluate(engine, s.seed, inits);
  nlohmann::json j = eval_json(e);
  j["algo"] = algorithm_name(algo);
  j["T_min"] = e.runs.empty() ? 0.0 : e.runs.front().T_min;
  j["scenario"] = scenario_json(s, c.scenario);
  if (c.json) {
    std::cout << j.dump() << std::endl;
  } else {
    std::printf("%s untrained, r_c = %g m, %d initial conditions: T mean %.2f s, variance %.2f s^2, covered %.0f%%, "
                "min separation %.2f m\n",
                algorithm_name(algo), s.comm_radius, inits, e.T_mean, e.T_var, 100 * e.covered_fraction,
                e.min_separation);
  }
  return 0;
}

int run_keys(bool json) {
  const auto keys = scenario_keys();
  if (json) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& k : keys)
      j.push_back({{"key", k.key}, {"default", k.default_value}, {"bounds", k.bounds}, {"doc", k.doc}});
    std::cout << nlohmann::json{{"keys", j}, {"rules", scenario_rules()}}.dump() << std::endl;
    return 0;
  }
  for (const auto& k : keys)
    std::printf("%-28s %-14s %-26s %s\n", k.key.c_str(), k.default_value.c_str(), k.bounds.c_str(), k.doc.c_str());
  std::printf("\nrules between keys:\n");
  for (const auto& r : scenario_rules()) std::printf("  %s\n", r.c_str());
  return 0;
}

}  // namespace uavcov::cli
