#include <openssl/evp.h>
#include "commands.h"
#include "record_commands.h"
#include "uavcov/dds/security.h"
#include "uavcov/dds/topics.h"
#include "uavcov/dds/trust.h"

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

std::string sha256_text(const std::string& bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &n, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("OpenSSL could not compute a SHA-256");
  std::string hex = "sha256:";
  char b[3];
  for (unsigned int k = 0; k < n; ++k) {
    std::snprintf(b, sizeof b, "%02x", md[k]);
    hex += b;
  }
  return hex;
}

nlohmann::json made(const Common& c, const Scenario& s, bool over_dds) {
  nlohmann::json overrides = nlohmann::json::array();
  for (const auto& set : c.sets) overrides.push_back(set);
  if (!c.seed.empty()) overrides.push_back("seed=" + c.seed);
  nlohmann::json file_hash = nullptr;
  if (!c.scenario.empty()) file_hash = sha256_text(read_file(c.scenario, "scenario file", kMaxScenarioBytes));
  // What DDS Security the fleet ran with: off, or the level its folder's governance says.
  // (A process checked its folder before it joined; launch's own folder is made to
  // security.protection.)
  std::string security = "off";
  if (over_dds && s.network.security_enabled) {
    const auto level = !s.network.security.empty() ? dds::security::check(s.network.security, "coordinator", -1).protection
                       : s.network.protection == SecurityProtection::Encrypt ? dds::security::Protection::Encrypt
                       : s.network.protection == SecurityProtection::Sign    ? dds::security::Protection::Sign
                                                                             : dds::security::Protection::None;
    security = level == dds::security::Protection::Encrypt ? "encrypted"
               : level == dds::security::Protection::Sign  ? "signed"
                                                           : "authenticated";
  }
  return {{"build", dds::build_id()},
          {"transport", !over_dds ? "in-process" : s.network.transport == Transport::Udp ? "dds/udp" : "dds/shm_udp"},
          {"security", !over_dds ? "in-process" : security},
          {"overrides", overrides},
          {"scenario_file", c.scenario.empty() ? nlohmann::json(nullptr) : nlohmann::json(c.scenario)},
          {"scenario_file_hash", file_hash}};
}


nlohmann::json episode_report(const Common& c, const Scenario& s, Algorithm algo, std::uint64_t init, const EpisodeResult& r,
                              const Grid& g) {
  nlohmann::json j = episode_json(r, g);
  j["algo"] = algorithm_name(algo);
  j["init"] = init;
  j["scenario"] = scenario_json(s, c.scenario);
  j["made"] = made(c, s, false);
  j["faults"] = faults_json(s);
  return j;
}

nlohmann::json eval_report(const Common& c, const Scenario& s, Algorithm algo, const EvalResult& e) {
  nlohmann::json j = eval_json(e);
  j["algo"] = algorithm_name(algo);
  j["T_min"] = e.runs.empty() ? 0.0 : e.runs.front().T_min;
  j["scenario"] = scenario_json(s, c.scenario);
  j["made"] = made(c, s, false);
  j["faults"] = faults_json(s);
  return j;
}

int run_episode(const Common& c, const std::string& algo_name, std::uint64_t init, const std::string& out_dir,
                const std::string& record) {
  const Scenario s = c.load();
  const Algorithm algo = parse_algorithm(algo_name);
  Engine engine(s, algo);
  EpisodeOptions opt;
  opt.trajectory = opt.coverage_curve = opt.network = !out_dir.empty();
  std::unique_ptr<rec::InProcessRecorder> recorder;
  std::unique_ptr<Team> team;
  if (!record.empty()) {
    recorder = std::make_unique<rec::InProcessRecorder>(record, s, engine.grid(), engine,
                                                        run_info(c, s, "in-process", algorithm_name(algo), command_line()));
    // As a fleet's agents: a learner's (empty) table behind the untrained policy, so that the
    // recorded statuses carry the same Q-table checksums.
    if (learns(algo)) team = std::make_unique<Team>(engine, algo, s.seed);
    opt.mode = EpisodeMode::Untrained;
  }
  const EpisodeResult r = engine.run(initial_positions(s, s.seed, init), opt);
  nlohmann::json recording;
  if (recorder) recording = finish_recording(*recorder);

  nlohmann::json j = episode_report(c, s, algo, init, r, engine.grid());
  if (!recording.is_null()) j["recording"] = recording;
  if (!out_dir.empty()) write_episode_files(out_dir, r, s, j);
  if (c.json) {
    std::cout << j.dump() << std::endl;
  } else {
    std::printf("T = %.2f s (%s), T_min = %.2f s, %d x %d gamma map, %d ticks, min separation %.2f m, hash %s\n",
                r.T, r.covered ? "area covered" : "TIME-OUT, area not covered", r.T_min, engine.grid().rows(),
                engine.grid().cols(), r.ticks, r.min_separation, hex64(r.hash).c_str());
    if (!out_dir.empty()) std::printf("wrote %s/{trajectory.csv,coverage.csv,network.csv,episode.json}\n", out_dir.c_str());
  }
  return recording.is_null() || recording["ok"].get<bool>() ? 0 : 1;
}

int run_eval(const Common& c, const std::string& algo_name, int inits) {
  const Scenario s = c.load();
  const Algorithm algo = parse_algorithm(algo_name);
  Engine engine(s, algo);
  const EvalResult e = evaluate(engine, s.seed, inits);
  const nlohmann::json j = eval_report(c, s, algo, e);
  if (c.json) {
    std::cout << j.dump() << std::endl;
  } else {
    std::printf("%s %s, r_c = %g m, %d initial conditions: T mean %.2f s, variance %.2f s^2, covered %.0f%%, "
                "min separation %.2f m\n",
                algorithm_name(algo), learns(algo) ? "untrained" : "(planner)", s.comm_radius, inits, e.T_mean, e.T_var, 100 * e.covered_fraction,
                e.min_separation);
  }
  return 0;
}

namespace {
std::string party_name(dds::Party p) {
  switch (p) {
    case dds::Party::World: return "world";
    case dds::Party::Coordinator: return "coordinator";
    case dds::Party::Indexed: return "the role it names";
    case dds::Party::OtherAgents: return "every other agent";
    case dds::Party::Agents: return "agents";
    case dds::Party::Observer: return "observers";
    case dds::Party::BenchPing: return "bench-ping";
    case dds::Party::BenchPong: return "bench-pong";
  }
  return "?";
}
std::string parties(const std::vector<dds::Party>& ps) {
  std::string o;
  for (dds::Party p : ps) o += (o.empty() ? "" : ", ") + party_name(p);
  return o;
}
std::string pattern_of(const dds::TopicSpec& t) {
  switch (t.naming) {
    case dds::Naming::Single: return t.base;
    case dds::Naming::PerAgent: return std::string(t.base) + "_<agent>";
    case dds::Naming::PerRole: return std::string(t.base) + "_world, " + t.base + "_<agent>";
  }
  return t.base;
}
std::string qos_of(const dds::TopicSpec& t) {
  return std::string(t.qos.reliable ? "reliable" : "best effort") + ", volatile, " +
         (t.qos.keep_last ? "keep last " + std::to_string(t.qos.depth) : std::string("keep all"));
}
}  // namespace

int run_topics(bool json, bool markdown) {
  const auto& table = dds::topic_table();
  if (json) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& t : table)
      j.push_back({{"name", pattern_of(t)}, {"type", t.type}, {"qos", qos_of(t)}, {"writers", parties(t.writers)},
                   {"readers", parties(t.readers)}, {"fleet", t.fleet}, {"kind", t.kind}, {"doc", t.doc}});
    std::cout << nlohmann::json{{"topics", j}}.dump() << std::endl;
    return 0;
  }
  if (markdown) {
    std::printf("# The fleet's topics\n\n");
    std::printf("Generated by `uavcov topics --markdown` (a test checks that this file is its output) from the one\n");
    std::printf("topic table (`idl/include/uavcov/dds/topics.h`) every writer and reader is made from, DDS\n");
    std::printf("Security's permissions are written from, and every observer subscribes through. `<agent>` is\n");
    std::printf("an agent's id; \"the role it names\" is agent `<agent>`, or the world on `uavcov_join_world`.\n");
    std::printf("Types are in `idl/uavcov.idl`. A sample is admitted only from a sender\n");
    std::printf("the writers column allows, from the participant the run bound to it (docs/architecture.md,\n");
    std::printf("\"Known senders\").\n\n");
    std::printf("| topic | type | QoS | written by | read by | what |\n| --- | --- | --- | --- | --- | --- |\n");
    for (const auto& t : table)
      std::printf("| `%s` | `%s` | %s | %s | %s | %s%s |\n", pattern_of(t).c_str(), t.type, qos_of(t).c_str(),
                  parties(t.writers).c_str(), parties(t.readers).c_str(), t.doc, t.fleet ? "" : " (not a fleet's topic)");
    return 0;
  }
  for (const auto& t : table)
    std::printf("%-44s %-30s %-34s %-26s %s\n", pattern_of(t).c_str(), t.type, qos_of(t).c_str(),
                parties(t.writers).c_str(), parties(t.readers).c_str());
  return 0;
}

int run_keys(bool json, bool markdown) {
  const auto keys = scenario_keys();
  if (markdown) {
    std::printf("# Scenario keys\n\n");
    std::printf("Generated by `uavcov keys --markdown` (a test checks that this file is its output). Every key\n");
    std::printf("can be set in a scenario's YAML (`motion: {dt: 0.5}`) or with `--set motion.dt=0.5`; a value outside\n");
    std::printf("its bounds, an unknown key, a key given twice or a wrong type is refused with the file, line,\n");
    std::printf("key and value. The bounds are what is physically meaningful for the model (docs/model.md,\n");
    std::printf("\"Bounds\").\n\n");
    std::printf("A key's scope says what it binds. `world`: the world a run happens in and a Q-table is learned\n");
    std::printf("in; it is in the scenario hash (Q-table files, checkpoints, results) and in a fleet's contract.\n");
    std::printf("`run`: a run's result but not its world (the seed, the learners' parameters); in the contract\n");
    std::printf("only. `deployment`: how and where a run is carried out, never its result; in neither, so the\n");
    std::printf("processes of one fleet may differ in it (docs/architecture.md, \"One contract per fleet\").\n\n");
    std::printf("| key | default | bounds | scope | meaning |\n| --- | --- | --- | --- | --- |\n");
    auto cell = [](std::string t) {  // a '|' inside a cell would end it
      for (std::size_t p = 0; (p = t.find('|', p)) != std::string::npos; p += 2) t.replace(p, 1, "\\|");
      return t;
    };
    for (const auto& k : keys)
      std::printf("| `%s` | %s | %s | %s | %s |\n", k.key.c_str(), cell(k.default_value).c_str(), cell(k.bounds).c_str(),
                  k.scope.c_str(), cell(k.doc).c_str());
    std::printf("\nRules between keys, checked after every key is read:\n\n");
    for (const auto& r : scenario_rules()) std::printf("- %s\n", r.c_str());
    return 0;
  }
  if (json) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& k : keys)
      j.push_back({{"key", k.key}, {"default", k.default_value}, {"bounds", k.bounds}, {"scope", k.scope}, {"doc", k.doc}});
    std::cout << nlohmann::json{{"keys", j}, {"rules", scenario_rules()}}.dump() << std::endl;
    return 0;
  }
  for (const auto& k : keys)
    std::printf("%-28s %-14s %-26s %-10s %s\n", k.key.c_str(), k.default_value.c_str(), k.bounds.c_str(), k.scope.c_str(),
                k.doc.c_str());
  std::printf("\nrules between keys:\n");
  for (const auto& r : scenario_rules()) std::printf("  %s\n", r.c_str());
  return 0;
}

}  // namespace uavcov::cli
