#include "uavcov/scenario.h"

#include <cctype>
#include <algorithm>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <set>
#include <sstream>
#include <functional>
#include <type_traits>

#include "uavcov/fileio.h"
#include "uavcov/grid.h"
#include "uavcov/rng.h"

namespace uavcov {
namespace {
std::string did_you_mean(const std::string& key, const std::vector<std::string>& names);

// ---------------------------------------------------------------- the key table
// Every key's own range: what is physically meaningful for the model (docs/model.md,
// "Bounds"). Rules between keys are in validate().
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;  // value must be > lo rather than >= lo
  bool hi_open = false;
};

Range closed(double lo, double hi) { return Range{lo, hi, false, false}; }
Range left_open(double lo, double hi) { return Range{lo, hi, true, false}; }
Range open(double lo, double hi) { return Range{lo, hi, true, true}; }

enum class Kind { Double, Int, Seed, Choice, Points, String, Custom };
using Scope = KeyScope;

// Typed access to one member of a Scenario, by pointers to members: a section and a field
// (`Scenario::motion`, `MotionConfig::dt`), or a field of the Scenario itself.
template <auto Section, auto Member>
struct In {
  static auto& get(Scenario& s) { return (s.*Section).*Member; }
  static const auto& cget(const Scenario& s) { return (s.*Section).*Member; }
};
template <auto Member>
struct Top {
  static auto& get(Scenario& s) { return s.*Member; }
  static const auto& cget(const Scenario& s) { return s.*Member; }
};

template <typename T>
struct Access {
  T& (*get)(Scenario&) = nullptr;
  const T& (*cget)(const Scenario&) = nullptr;
};
template <typename A>
int choice_get(const Scenario& s) {
  return static_cast<int>(A::cget(s));
}
template <typename A>
void choice_set(Scenario& s, int v) {
  using E = std::decay_t<decltype(A::get(s))>;
  A::get(s) = static_cast<E>(v);
}

struct Field {
  const char* key;
  Kind kind;
  const char* doc;
  Range range;
  Access<double> dbl;
  Access<int> integer;
  Access<std::uint64_t> seed;
  Access<std::vector<Vec2>> points;
  Access<std::string> str;
  std::vector<const char*> choices;
  int (*get_choice)(const Scenario&) = nullptr;
  void (*set_choice)(Scenario&, int) = nullptr;
  // Custom (structured) keys: parse a YAML node, show the value, feed the hash.
  void (*parse)(Scenario&, const YAML::Node&, const std::string& where) = nullptr;
  std::string (*show_value)(const Scenario&) = nullptr;
  void (*hash)(const Scenario&, const std::function<void(std::uint64_t)>& mix) = nullptr;
  // What the key binds (KeyScope): the world of the scenario hash, a run's result, or neither.
  Scope scope = Scope::World;
};

template <typename A>
Field dbl(const char* key, Scope scope, const char* doc, Range r) {
  Field f{key, Kind::Double, doc, r, {}, {}, {}, {}, {}, {}, nullptr, nullptr};
  f.scope = scope;
  f.dbl = {&A::get, &A::cget};
  return f;
}
template <typename A>
Field integer(const char* key, Scope scope, const char* doc, Range r) {
  Field f{key, Kind::Int, doc, r, {}, {}, {}, {}, {}, {}, nullptr, nullptr};
  f.scope = scope;
  f.integer = {&A::get, &A::cget};
  return f;
}
template <typename A>
Field text(const char* key, Scope scope, const char* doc) {
  Field f{key, Kind::String, doc, {}, {}, {}, {}, {}, {}, {}, nullptr, nullptr};
  f.scope = scope;
  f.str = {&A::get, &A::cget};
  return f;
}
template <typename A>
Field choice(const char* key, Scope scope, const char* doc, std::vector<const char*> names) {
  Field f{key, Kind::Choice, doc, {}, {}, {}, {}, {}, {}, std::move(names), &choice_get<A>, &choice_set<A>};
  f.scope = scope;
  return f;
}

// ------------------------------------------------------------------ faults.* (docs/faults.md)
[[noreturn]] void fail(const std::string& where, const std::string& key, const std::string& what);
std::string show(const YAML::Node& n);
std::string mark_of(const std::string& file, const YAML::Mark& m);
double parse_double(const YAML::Node& n, const std::string& where, const std::string& key);
long long parse_integer(const YAML::Node& n, const std::string& where, const std::string& key);

// The place of a node inside a key's value: the file position for YAML, the --set text otherwise.
std::string at(const YAML::Node& n, const std::string& where) {
  const auto colon = where.find(':');
  if (where.rfind("--set ", 0) == 0 || colon == std::string::npos || n.Mark().line < 0) return where;
  return mark_of(where.substr(0, colon), n.Mark());
}

// A list of maps whose keys are all among `allowed`.
void check_map(const YAML::Node& n, const std::string& where, const std::string& item,
               const std::vector<std::string>& allowed) {
  if (!n.IsMap()) fail(at(n, where), item, "expected a map, got " + show(n));
  std::set<std::string> seen;
  for (auto it = n.begin(); it != n.end(); ++it) {
    const std::string k = it->first.Scalar();
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end()) {
      std::string names;
      for (const auto& a : allowed) names += (names.empty() ? "" : ", ") + a;
      fail(at(it->first, where), item, "unknown key '" + k + "'" + did_you_mean(k, allowed) + " (allowed: " + names + ")");
    }
    if (!seen.insert(k).second) fail(at(it->first, where), item, "key '" + k + "' given twice");
  }
}

FaultWindow parse_window(const YAML::Node& n, const std::string& where, const std::string& item) {
  FaultWindow w;
  if (n["start"]) w.start = parse_double(n["start"], at(n["start"], where), item + ".start");
  if (n["end"]) w.end = parse_double(n["end"], at(n["end"], where), item + ".end");
  if (n["episode"]) w.episode = static_cast<int>(parse_integer(n["episode"], at(n["episode"], where), item + ".episode"));
  if (w.start < 0) fail(at(n["start"], where), item + ".start", "value " + std::to_string(w.start) + " is negative");
  if (!(w.end > w.start)) fail(at(n["end"], where), item + ".end", "the window ends before it starts");
  if (n["episode"] && w.episode < 0) fail(at(n["episode"], where), item + ".episode", "must be >= 0");
  return w;
}

template <typename T, typename F>
std::vector<T> parse_list(const YAML::Node& n, const std::string& where, const std::string& key, F one) {
  std::vector<T> out;
  if (n.IsNull()) return out;
  if (!n.IsSequence()) fail(where, key, "expected a list, got " + show(n));
  for (std::size_t i = 0; i < n.size(); ++i) out.push_back(one(n[i], key + "[" + std::to_string(i) + "]"));
  return out;
}

void parse_links(Scenario& s, const YAML::Node& n, const std::string& where) {
  s.faults.links = parse_list<LinkFault>(n, where, "faults.links", [&](const YAML::Node& e, const std::string& item) {
    check_map(e, where, item, {"from", "to", "loss", "delay", "start", "end", "episode"});
    LinkFault f;
    if (e["from"]) f.from = static_cast<int>(parse_integer(e["from"], at(e["from"], where), item + ".from"));
    if (e["to"]) f.to = static_cast<int>(parse_integer(e["to"], at(e["to"], where), item + ".to"));
    if (e["loss"]) f.loss = parse_double(e["loss"], at(e["loss"], where), item + ".loss");
    if (e["delay"]) f.delay = parse_double(e["delay"], at(e["delay"], where), item + ".delay");
    if (!e["loss"] && !e["delay"]) fail(at(e, where), item, "needs loss or delay");
    if (!(f.loss >= 0 && f.loss <= 1)) fail(at(e["loss"], where), item + ".loss", "must be >= 0 and <= 1");
    if (!(f.delay >= 0 && f.delay <= 60)) fail(at(e["delay"], where), item + ".delay", "must be >= 0 and <= 60 s");
    f.when = parse_window(e, where, item);
    return f;
  });
}

void parse_partitions(Scenario& s, const YAML::Node& n, const std::string& where) {
  s.faults.partitions = parse_list<PartitionFault>(n, where, "faults.partitions", [&](const YAML::Node& e, const std::string& item) {
    check_map(e, where, item, {"groups", "start", "end", "episode"});
    PartitionFault p;
    const YAML::Node g = e["groups"];
    if (!g || !g.IsSequence() || g.size() < 1) fail(at(e, where), item + ".groups", "expected a list of groups of agent ids");
    for (std::size_t k = 0; k < g.size(); ++k) {
      const std::string gi = item + ".groups[" + std::to_string(k) + "]";
      if (!g[k].IsSequence()) fail(at(g[k], where), gi, "expected a list of agent ids, got " + show(g[k]));
      std::vector<int> ids;
      for (std::size_t m = 0; m < g[k].size(); ++m)
        ids.push_back(static_cast<int>(parse_integer(g[k][m], at(g[k][m], where), gi)));
      p.groups.push_back(ids);
    }
    p.when = parse_window(e, where, item);
    return p;
  });
}

void parse_processes(Scenario& s, const YAML::Node& n, const std::string& where) {
  s.faults.processes = parse_list<ProcessFault>(n, where, "faults.processes", [&](const YAML::Node& e, const std::string& item) {
    check_map(e, where, item, {"agent", "role", "kill", "restart", "stall"});
    ProcessFault f;
    if (e["agent"] && e["role"]) fail(at(e, where), item, "give agent or role, not both");
    if (e["agent"]) {
      f.agent = static_cast<int>(parse_integer(e["agent"], at(e["agent"], where), item + ".agent"));
    } else if (e["role"]) {
      const std::string r = e["role"].IsScalar() ? e["role"].Scalar() : "";
      if (r == "world") f.role = FaultRole::World;
      else if (r == "coordinator") f.role = FaultRole::Coordinator;
      else fail(at(e["role"], where), item + ".role", "unknown role " + show(e["role"]) + " (allowed: world, coordinator)");
    } else {
      fail(at(e, where), item, "needs agent or role");
    }
    int kinds = 0;
    for (const char* k : {"kill", "restart", "stall"}) kinds += e[k] ? 1 : 0;
    if (kinds != 1) fail(at(e, where), item, "needs exactly one of kill, restart, stall");
    const char* kind = e["kill"] ? "kill" : e["restart"] ? "restart" : "stall";
    f.kind = e["kill"] ? ProcessFaultKind::Kill : e["restart"] ? ProcessFaultKind::Restart : ProcessFaultKind::Stall;
    const YAML::Node d = e[kind];
    const std::string ki = item + "." + kind;
    check_map(d, where, ki, f.kind == ProcessFaultKind::Stall ? std::vector<std::string>{"episode", "time", "seconds"}
                                                                : std::vector<std::string>{"episode", "time"});
    if (!d["episode"]) fail(at(d, where), ki, "needs episode");
    f.episode = static_cast<int>(parse_integer(d["episode"], at(d["episode"], where), ki + ".episode"));
    if (f.episode < 0) fail(at(d["episode"], where), ki + ".episode", "must be >= 0");
    if (d["time"]) f.time = parse_double(d["time"], at(d["time"], where), ki + ".time");
    if (f.time < 0) fail(at(d["time"], where), ki + ".time", "must be >= 0");
    if (f.kind == ProcessFaultKind::Restart && d["time"]) fail(at(d["time"], where), ki + ".time", "a restart happens at the start of its episode");
    if (f.kind == ProcessFaultKind::Stall) {
      if (!d["seconds"]) fail(at(d, where), ki, "needs seconds");
      f.seconds = parse_double(d["seconds"], at(d["seconds"], where), ki + ".seconds");
      if (!(f.seconds > 0 && f.seconds <= 3600)) fail(at(d["seconds"], where), ki + ".seconds", "must be > 0 and <= 3600");
    }
    if (f.role != FaultRole::Agent && f.kind != ProcessFaultKind::Kill)
      fail(at(e, where), item, "the world and the coordinator can only be killed");
    return f;
  });
}

std::string show_window(const FaultWindow& w) {
  std::string s;
  if (w.start > 0) s += ", start: " + std::to_string(w.start);
  if (std::isfinite(w.end)) s += ", end: " + std::to_string(w.end);
  if (w.episode >= 0) s += ", episode: " + std::to_string(w.episode);
  return s;
}

void hash_window(const FaultWindow& w, const std::function<void(std::uint64_t)>& mix) {
  std::uint64_t a, b;
  std::memcpy(&a, &w.start, 8);
  std::memcpy(&b, &w.end, 8);
  mix(a);
  mix(b);
  mix(static_cast<std::uint64_t>(w.episode));
}
std::uint64_t dbits(double d) {
  std::uint64_t b;
  std::memcpy(&b, &d, 8);
  return b;
}

using S = Scenario;
const std::vector<Field>& fields() {
  static const std::vector<Field> table = [] {
    std::vector<Field> t;
    {
      Field f{"seed", Kind::Seed, "run seed: initial positions, per-agent streams (decimal)", {}, {}, {}, {}, {}, {}, {},
              nullptr, nullptr};
      f.scope = Scope::Run;
      f.seed = {&Top<&S::seed>::get, &Top<&S::seed>::cget};
      t.push_back(f);
    }
    t.push_back(dbl<In<&S::area, &AreaConfig::width>>("area.width", Scope::World, "m, horizontal side m", left_open(0, 1e5)));
    t.push_back(dbl<In<&S::area, &AreaConfig::height>>("area.height", Scope::World, "m, vertical side n", left_open(0, 1e5)));
    t.push_back(integer<In<&S::agents, &AgentsConfig::count>>("agents.count", Scope::World, "N, number of UAVs", closed(1, 1000)));
    {
      Field f{"agents.initial_positions", Kind::Points, "list of [x, y] in m inside the area; random if absent", {},
              {}, {}, {}, {}, {}, {}, nullptr, nullptr};
      f.scope = Scope::World;
      using A = In<&S::agents, &AgentsConfig::initial_positions>;
      f.points = {&A::get, &A::cget};
      t.push_back(f);
    }
    t.push_back(dbl<In<&S::agents, &AgentsConfig::min_start_separation>>(
        "agents.min_start_separation", Scope::World, "m, random starts are at least this far apart", closed(0, 1e4)));
    t.push_back(dbl<Top<&S::sensing_radius>>("sensing.radius", Scope::World, "m, perceived radius r_s", left_open(0, 1e4)));
    t.push_back(dbl<Top<&S::comm_radius>>("comm.radius", Scope::World, "m, communication distance r_c", closed(0, 1e6)));
    t.push_back(dbl<In<&S::motion, &MotionConfig::dt>>("motion.dt", Scope::World, "s, time step", closed(1e-3, 5)));
    t.push_back(dbl<In<&S::motion, &MotionConfig::v_max>>("motion.v_max", Scope::World, "m/s, |v_max|", closed(0.01, 100)));
    t.push_back(dbl<In<&S::motion, &MotionConfig::d>>("motion.d", Scope::World, "m, avoidance distance d", left_open(0, 1000)));
    t.push_back(dbl<In<&S::motion, &MotionConfig::h>>("motion.h", Scope::World, "bump function parameter h", open(0, 1)));
    t.push_back(dbl<In<&S::motion, &MotionConfig::c_alpha>>("motion.c_alpha", Scope::World, "repulsion gain c^alpha", closed(0, 100)));
    t.push_back(dbl<In<&S::motion, &MotionConfig::c1_gamma>>("motion.c1_gamma", Scope::World, "PD proportional gain c1^gamma",
                                                             left_open(0, 100)));
    t.push_back(dbl<In<&S::motion, &MotionConfig::c2_gamma>>("motion.c2_gamma", Scope::World, "PD derivative gain c2^gamma",
                                                             closed(0, 100)));
    t.push_back(dbl<In<&S::motion, &MotionConfig::epsilon>>("motion.epsilon", Scope::World, "m, reach tolerance (4.5)",
                                                            left_open(0, 1000)));
    t.push_back(choice<In<&S::motion, &MotionConfig::speed_limit>>(
        "motion.speed_limit", Scope::World, "clamp: |v| <= v_max after (3.2); none: no limit", {"clamp", "none"}));
    t.push_back(choice<In<&S::motion, &MotionConfig::bump_argument>>(
        "motion.bump_argument", Scope::World, "sigma: rho_h(z/d_sigma); literal: rho_h(z/d)", {"sigma", "literal"}));
    t.push_back(dbl<In<&S::reward, &RewardConfig::r_ref>>("reward.r_ref", Scope::World, "maximum episodic reward", left_open(0, 1e6)));
    t.push_back(dbl<In<&S::reward, &RewardConfig::c_r>>("reward.c_r", Scope::World, "repeat penalty growth c_r", closed(0, 2)));
    t.push_back(dbl<In<&S::reward, &RewardConfig::c1_T>>("reward.c1_T", Scope::World, "R(T) = 0 above c1_T * T_min", left_open(1, 100)));
    t.push_back(dbl<In<&S::reward, &RewardConfig::c2_T>>("reward.c2_T", Scope::World, "R(T) = r_ref at or below c2_T * T_min",
                                                         left_open(1, 100)));
    t.push_back(dbl<In<&S::reward, &RewardConfig::diagonal>>(
        "reward.diagonal", Scope::World, "reward of a diagonal move to an uncovered point (a penalty)", closed(-100, 0)));
    t.push_back(dbl<In<&S::reward, &RewardConfig::repeat>>("reward.repeat", Scope::World, "base of the repeat penalty",
                                                           closed(-100, 0)));
    t.push_back(choice<In<&S::reward, &RewardConfig::timing>>(
        "reward.timing", Scope::World, "step reward looked up when the target is reached (arrival) or chosen (choice)",
        {"arrival", "choice"}));
    t.push_back(dbl<In<&S::episode, &EpisodeConfig::init_time>>("episode.init_time", Scope::World, "s added to T (thesis: 0.3)",
                                                                closed(0, 60)));
    t.push_back(dbl<In<&S::episode, &EpisodeConfig::timeout_factor>>(
        "episode.timeout_factor", Scope::World, "stop once T > factor * N * T_min", left_open(0, 100)));
    t.push_back(choice<In<&S::decision, &DecisionConfig::tie_break>>(
        "decision.tie_break", Scope::World, "equal Q-values: lowest or highest action number", {"lowest_action", "highest_action"}));
    t.push_back(choice<In<&S::decision, &DecisionConfig::conflict_rule>>(
        "decision.conflict_rule", Scope::World, "same next point: closer agent keeps it (ties: lower id), or lower id keeps it",
        {"closer", "lower_id"}));
    t.push_back(dbl<In<&S::mcq, &McqConfig::alpha>>("mcq.alpha", Scope::Run, "MC-Q learning rate alpha", left_open(0, 1)));
    t.push_back(dbl<In<&S::mcq, &McqConfig::gamma>>("mcq.gamma", Scope::Run, "MC-Q discount gamma", closed(0, 1)));
    t.push_back(dbl<In<&S::mcq, &McqConfig::w>>("mcq.w", Scope::Run, "MC-Q cooperative weight w (5.2)", closed(0, 1)));
    t.push_back(dbl<In<&S::mcq, &McqConfig::backprop_below_rc>>(
        "mcq.backprop_below_rc", Scope::Run, "m, Algorithm 3 back-propagation when r_c is below this", closed(0, 1e6)));
    t.push_back(dbl<In<&S::miq, &MiqConfig::p_start>>("miq.p_start", Scope::Run, "MI-Q exploration P_start", closed(0, 1)));
    t.push_back(dbl<In<&S::miq, &MiqConfig::p_stop>>("miq.p_stop", Scope::Run, "MI-Q exploration P_stop", closed(0, 1)));
    t.push_back(dbl<In<&S::miq, &MiqConfig::lambda_d>>("miq.lambda_d", Scope::Run, "MI-Q decay lambda_d per simulated tick",
                                                       closed(0, 1)));
    t.push_back(integer<In<&S::mcq, &McqConfig::episodes>>("mcq.episodes", Scope::Run, "MC-Q N_T, maximum training episodes",
                                                           closed(1, 1e9)));
    t.push_back(integer<In<&S::miq, &MiqConfig::episodes>>("miq.episodes", Scope::Run, "MI-Q N_T, maximum training episodes",
                                                           closed(1, 1e9)));
    t.push_back(integer<In<&S::training, &TrainingConfig::stop_unchanged>>(
        "training.stop_unchanged", Scope::Run, "stop when T is unchanged for this many episodes; 0: never", closed(0, 1e9)));
    t.push_back(choice<In<&S::training, &TrainingConfig::keep_best>>(
        "training.keep_best", Scope::Run,
        "also test greedily the tables kept after the learning episode of the shortest T, and report the shortest of "
        "that test, the final tables' test and the untrained episode as the trained T (not in the thesis)",
        {"false", "true"}));
    t.push_back(integer<In<&S::training, &TrainingConfig::checkpoint_every>>(
        "training.checkpoint_every", Scope::Deployment, "episodes between checkpoints with --save; 0: at the end", closed(0, 1e9)));
    t.push_back(choice<In<&S::network, &NetworkConfig::transport>>(
        "network.transport", Scope::Deployment, "udp: UDPv4 only; shm_udp: shared memory too (a dead or stopped peer can then make others lose samples)",
        {"shm_udp", "udp"}));
    t.push_back(text<In<&S::network, &NetworkConfig::peers>>("network.peers", Scope::Deployment,
                                                             "comma-separated IPv4 initial peers; empty: multicast"));
    t.push_back(text<In<&S::network, &NetworkConfig::discovery_server>>(
        "network.discovery_server", Scope::Deployment, "IP:PORT of a Fast DDS discovery server (IP:PORT@PREFIX: with its GUID prefix, a secured server's); empty: none"));
    t.push_back(integer<In<&S::network, &NetworkConfig::observers>>(
        "network.observers", Scope::Deployment,
        "observers (launch --record's recorder) every process waits to have matched before a run", closed(0, 8)));
    t.push_back(dbl<In<&S::network, &NetworkConfig::pace>>(
        "network.pace", Scope::Deployment,
        "at most this many simulated s per s of wall time (the world waits: someone watches the run); 0: as fast as it can",
        closed(0, 1e6)));
    t.push_back(integer<In<&S::network, &NetworkConfig::max_initial_peers>>(
        "network.max_initial_peers", Scope::Deployment, "participants tried per peer address", closed(1, 120)));
    t.push_back(dbl<In<&S::network, &NetworkConfig::deadline>>(
        "network.deadline", Scope::Deployment, "s of wall time before a silent process is called dead", closed(0.1, 3600)));
    t.push_back(dbl<In<&S::network, &NetworkConfig::discovery_timeout>>(
        "network.discovery_timeout", Scope::Deployment, "s of wall time to wait for every process to appear", closed(0.1, 3600)));
    t.push_back(dbl<In<&S::network, &NetworkConfig::liveliness>>(
        "network.liveliness", Scope::Deployment, "s: an agent process unheard this long (its DDS participant lease) is lost", closed(0.1, 3600)));
    t.push_back(dbl<In<&S::network, &NetworkConfig::heartbeat_period>>(
        "network.heartbeat_period", Scope::Deployment,
        "s between a reliable writer's heartbeats while samples are unacknowledged: how soon a lost sample is sent "
        "again; 0: 0.05 s per 10 agents, within 0.05-0.5 s",
        closed(0, 10)));
    t.push_back(choice<In<&S::network, &NetworkConfig::security_enabled>>(
        "security.enabled", Scope::Deployment,
        "DDS Security: authentication and per-identity permissions (docs/security.md); false: anyone on the domain may join",
        {"false", "true"}));
    t.push_back(choice<In<&S::network, &NetworkConfig::protection>>(
        "security.protection", Scope::Deployment,
        "what launch's per-run identities protect beyond that: none; sign: every RTPS message; encrypt: AES-GCM on everything",
        {"none", "sign", "encrypt"}));
    t.push_back(text<In<&S::network, &NetworkConfig::security>>(
        "security.dir", Scope::Deployment, "folder of the security files made by uavcov security init"));
    t.push_back(dbl<In<&S::network, &NetworkConfig::test_loss>>(
        "network.test_loss", Scope::Deployment, "fraction of RTPS data messages Fast DDS's test UDP transport drops (UDP only)", closed(0, 0.9)));
    {
      Field f{"faults.links", Kind::Custom, "[{from, to, loss, delay, start, end, episode}]: lost or late exchanges", {}, {},
              {}, {}, {}, {}, {}, nullptr, nullptr};
      f.scope = Scope::World;
      f.parse = &parse_links;
      f.show_value = [](const Scenario& s) {
        std::string o;
        for (const auto& l : s.faults.links)
          o += (o.empty() ? "" : ", ") + std::string("{from: ") + std::to_string(l.from) + ", to: " + std::to_string(l.to) +
               ", loss: " + std::to_string(l.loss) + ", delay: " + std::to_string(l.delay) + show_window(l.when) + "}";
        return "[" + o + "]";
      };
      f.hash = [](const Scenario& s, const std::function<void(std::uint64_t)>& mix) {
        mix(s.faults.links.size());
        for (const auto& l : s.faults.links) {
          mix(static_cast<std::uint64_t>(l.from));
          mix(static_cast<std::uint64_t>(l.to));
          mix(dbits(l.loss));
          mix(dbits(l.delay));
          hash_window(l.when, mix);
        }
      };
      t.push_back(f);
    }
    {
      Field f{"faults.partitions", Kind::Custom, "[{groups: [[ids], ...], start, end, episode}]: no exchange across groups",
              {}, {}, {}, {}, {}, {}, {}, nullptr, nullptr};
      f.scope = Scope::World;
      f.parse = &parse_partitions;
      f.show_value = [](const Scenario& s) {
        std::string o;
        for (const auto& p : s.faults.partitions) {
          std::string g;
          for (const auto& grp : p.groups) {
            std::string ids;
            for (int i : grp) ids += (ids.empty() ? "" : ", ") + std::to_string(i);
            g += (g.empty() ? "" : ", ") + ("[" + ids + "]");
          }
          o += (o.empty() ? "" : ", ") + ("{groups: [" + g + "]" + show_window(p.when) + "}");
        }
        return "[" + o + "]";
      };
      f.hash = [](const Scenario& s, const std::function<void(std::uint64_t)>& mix) {
        mix(s.faults.partitions.size());
        for (const auto& p : s.faults.partitions) {
          mix(p.groups.size());
          for (const auto& g : p.groups) {
            mix(g.size());
            for (int i : g) mix(static_cast<std::uint64_t>(i));
          }
          hash_window(p.when, mix);
        }
      };
      t.push_back(f);
    }
    {
      Field f{"faults.processes", Kind::Custom,
              "[{agent | role, kill | restart | stall: {episode, time, seconds}}]: processes that die, return or stall",
              {}, {}, {}, {}, {}, {}, {}, nullptr, nullptr};
      f.scope = Scope::World;
      f.parse = &parse_processes;
      f.show_value = [](const Scenario& s) {
        std::string o;
        for (const auto& p : s.faults.processes) {
          const std::string who = p.role == FaultRole::Agent ? "agent: " + std::to_string(p.agent)
                                  : p.role == FaultRole::World ? std::string("role: world") : std::string("role: coordinator");
          const char* k = p.kind == ProcessFaultKind::Kill ? "kill" : p.kind == ProcessFaultKind::Restart ? "restart" : "stall";
          o += (o.empty() ? "" : ", ") + ("{" + who + ", " + k + ": {episode: " + std::to_string(p.episode) +
                                          ", time: " + std::to_string(p.time) +
                                          (p.kind == ProcessFaultKind::Stall ? ", seconds: " + std::to_string(p.seconds) : "") + "}}");
        }
        return "[" + o + "]";
      };
      f.hash = [](const Scenario& s, const std::function<void(std::uint64_t)>& mix) {
        mix(s.faults.processes.size());
        for (const auto& p : s.faults.processes) {
          mix(static_cast<std::uint64_t>(p.role));
          mix(static_cast<std::uint64_t>(p.agent));
          mix(static_cast<std::uint64_t>(p.kind));
          mix(static_cast<std::uint64_t>(p.episode));
          mix(dbits(p.time));
          mix(dbits(p.seconds));
        }
      };
      t.push_back(f);
    }
    t.push_back(choice<In<&S::faults, &FaultsConfig::lost_cells>>(
        "faults.lost_cells", Scope::World, "γ cells only a lost UAV knew: recover (covered again by the living) or keep",
        {"recover", "keep"}));
    // The safety layer enters the hash only when it is on, so that the hashes of scenarios
    // without it (and their Q-table files) stayed what they were before it existed.
    t.push_back(choice<In<&S::safety, &SafetyConfig::enabled>>(
        "safety.enabled", Scope::World, "a velocity filter keeping every pair safety.min_separation apart at every tick (not in the thesis)",
        {"false", "true"}));
    t.back().hash = [](const Scenario& s, const std::function<void(std::uint64_t)>& mix) {
      if (!s.safety.enabled) return;
      mix(0x5afe);
      mix(dbits(s.safety.min_separation));
    };
    t.push_back(dbl<In<&S::safety, &SafetyConfig::min_separation>>(
        "safety.min_separation", Scope::World, "m kept between every pair of UAVs at every tick by the safety layer", closed(0.01, 1e4)));
    t.back().hash = [](const Scenario&, const std::function<void(std::uint64_t)>&) {};  // with safety.enabled
    t.push_back(dbl<In<&S::record, &RecordConfig::fine_cell>>(
        "record.fine_cell", Scope::Run, "m, small-square side of the covered-area curve", closed(1e-3, 1e4)));
    t.push_back(dbl<In<&S::record, &RecordConfig::near_miss>>(
        "record.near_miss", Scope::Run, "m, ticks with two agents closer than this are counted", closed(0, 1e4)));
    t.push_back(integer<In<&S::record, &RecordConfig::every>>(
        "record.every", Scope::Deployment,
        "a recording draws its scene and network channels at every k-th tick (the raw channels hold every tick)",
        closed(1, 1000000)));
    return t;
  }();
  return table;
}

const Field* find_field(const std::string& key) {
  for (const auto& f : fields())
    if (key == f.key) return &f;
  return nullptr;
}

// " (did you mean 'comm.radius'?)" for a key a letter or two from one of `names`, or one
// whose last part is a key's (radius -> comm.radius); "" for none.
std::string did_you_mean(const std::string& key, const std::vector<std::string>& names) {
  auto distance = [](const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
      std::size_t diag = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= b.size(); ++j) {
        const std::size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
        diag = up;
      }
    }
    return row[b.size()];
  };
  std::vector<std::string> same_last;  // keys whose last part is `key`
  std::string best;
  std::size_t best_d = std::max<std::size_t>(2, key.size() / 5) + 1;
  for (const std::string& n : names) {
    const auto dot = n.rfind('.');
    if (key.find('.') == std::string::npos && dot != std::string::npos && n.substr(dot + 1) == key) same_last.push_back(n);
    const std::size_t d = distance(key, n);
    if (d < best_d) {
      best = n;
      best_d = d;
    }
  }
  if (!same_last.empty()) {
    std::string list;
    for (std::size_t i = 0; i < same_last.size(); ++i)
      list += (i == 0 ? "'" : i + 1 == same_last.size() ? " or '" : ", '") + same_last[i] + "'";
    return " (did you mean " + list + "?)";
  }
  return best.empty() ? "" : " (did you mean '" + best + "'?)";
}

std::vector<std::string> key_names() {
  std::vector<std::string> v;
  for (const auto& f : fields()) {
    v.emplace_back(f.key);
    for (std::string k = f.key; k.rfind('.') != std::string::npos;) {  // and its sections
      k = k.substr(0, k.rfind('.'));
      if (std::find(v.begin(), v.end(), k) == v.end()) v.push_back(k);
    }
  }
  return v;
}

bool is_section(const std::string& prefix) {
  const std::string p = prefix + ".";
  for (const auto& f : fields())
    if (std::strncmp(f.key, p.c_str(), p.size()) == 0) return true;
  return false;
}

std::string mark_of(const std::string& file, const YAML::Mark& m) {
  std::ostringstream o;
  o << file;
  if (m.line >= 0) o << ":" << (m.line + 1) << ":" << (m.column + 1);
  return o.str();
}

std::string show(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "null";
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  YAML::Emitter e;
  e.SetSeqFormat(YAML::Flow);
  e.SetMapFormat(YAML::Flow);
  e << n;
  return e.c_str();
}

[[noreturn]] void fail(const std::string& where, const std::string& key, const std::string& what) {
  throw ScenarioError(where + ": key '" + key + "': " + what);
}

// The shortest decimal that reads back as the same double.
std::string fmt(double v) {
  char buf[32];
  if (v == std::floor(v) && std::fabs(v) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  for (int p = 1; p <= 17; ++p) {
    std::snprintf(buf, sizeof buf, "%.*g", p, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

std::string bounds_of(const Range& r) {
  std::ostringstream need;
  if (std::isfinite(r.lo)) need << (r.lo_open ? "> " : ">= ") << fmt(r.lo);
  if (std::isfinite(r.lo) && std::isfinite(r.hi)) need << " and ";
  if (std::isfinite(r.hi)) need << (r.hi_open ? "< " : "<= ") << fmt(r.hi);
  return need.str();
}

double parse_double(const YAML::Node& n, const std::string& where, const std::string& key) {
  if (!n.IsScalar()) fail(where, key, "expected a number, got " + show(n));
  const std::string& s = n.Scalar();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(v))
    fail(where, key, "expected a finite number, got " + show(n));
  return v;
}

long long parse_integer(const YAML::Node& n, const std::string& where, const std::string& key) {
  if (!n.IsScalar()) fail(where, key, "expected an integer, got " + show(n));
  const std::string& s = n.Scalar();
  const bool negative = !s.empty() && s[0] == '-';
  std::uint64_t mag = 0;
  if (!parse_decimal(negative ? s.substr(1) : s, mag) || mag > static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
    fail(where, key, "expected a decimal integer, got " + show(n));
  return negative ? -static_cast<long long>(mag) : static_cast<long long>(mag);
}

void set_field(Scenario& s, const Field& f, const YAML::Node& n, const std::string& where) {
  const std::string key = f.key;
  switch (f.kind) {
    case Kind::Double:
      f.dbl.get(s) = parse_double(n, where, key);
      break;
    case Kind::Int:
      f.integer.get(s) = static_cast<int>(parse_integer(n, where, key));
      break;
    case Kind::Seed: {
      std::uint64_t v = 0;
      if (!n.IsScalar() || !parse_decimal(n.Scalar(), v))
        fail(where, key, "expected a decimal integer from 0 to 2^64 - 1 without leading zeros, got " + show(n));
      f.seed.get(s) = v;
      break;
    }
    case Kind::Choice: {
      if (!n.IsScalar()) fail(where, key, "expected one of the names below, got " + show(n));
      for (std::size_t i = 0; i < f.choices.size(); ++i) {
        if (n.Scalar() == f.choices[i]) {
          f.set_choice(s, static_cast<int>(i));
          return;
        }
      }
      std::string allowed;
      for (const char* c : f.choices) allowed += std::string(allowed.empty() ? "" : ", ") + c;
      fail(where, key, "unknown value " + show(n) + " (allowed: " + allowed + ")");
    }
    case Kind::String:
      if (!n.IsScalar() && !n.IsNull()) fail(where, key, "expected a string, got " + show(n));
      f.str.get(s) = n.IsNull() ? std::string() : n.Scalar();
      break;
    case Kind::Custom:
      f.parse(s, n, where);
      break;
    case Kind::Points: {
      std::vector<Vec2> pts;
      if (n.IsNull()) {
        f.points.get(s).clear();
        break;
      }
      if (!n.IsSequence()) fail(where, key, "expected a list of [x, y] pairs, got " + show(n));
      for (std::size_t i = 0; i < n.size(); ++i) {
        const YAML::Node p = n[i];
        const std::string item = key + "[" + std::to_string(i) + "]";
        if (!p.IsSequence() || p.size() != 2) fail(where, item, "expected [x, y], got " + show(p));
        pts.emplace_back(parse_double(p[0], where, item), parse_double(p[1], where, item));
      }
      f.points.get(s) = std::move(pts);
      break;
    }
  }
}

void walk(Scenario& s, const YAML::Node& node, const std::string& prefix, const std::string& file) {
  std::set<std::string> seen;  // YAML forbids a key twice in one map; yaml-cpp keeps both
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string where = mark_of(file, it->first.Mark());
    if (!it->first.IsScalar()) throw ScenarioError(where + ": keys must be plain names, got " + show(it->first));
    const std::string key = prefix.empty() ? it->first.Scalar() : prefix + "." + it->first.Scalar();
    if (!seen.insert(it->first.Scalar()).second) {
      const auto first = s.origin.find(key);
      throw ScenarioError(where + ": key '" + key + "' given twice" +
                          (first != s.origin.end() ? " (first at " + first->second + ")" : std::string()));
    }
    if (const Field* f = find_field(key)) {
      set_field(s, *f, it->second, mark_of(file, it->second.Mark()));
      s.origin[key] = mark_of(file, it->second.Mark());
    } else if (is_section(key)) {
      if (!it->second.IsMap()) fail(where, key, "expected a section (a map of keys), got " + show(it->second));
      s.origin[key] = where;
      walk(s, it->second, key, file);
    } else {
      throw ScenarioError(where + ": unknown key '" + key + "'" + did_you_mean(key, key_names()));
    }
  }
}

Scenario load_yaml(const std::string& text, const std::string& file) {
  Scenario s;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(mark_of(file, e.mark) + ": malformed YAML: " + e.msg);
  }
  if (root.IsNull()) return s;  // an empty file: all defaults
  if (!root.IsMap()) throw ScenarioError(mark_of(file, root.Mark()) + ": the scenario must be a map of keys, got " + show(root));
  walk(s, root, "", file);
  return s;
}

bool ipv4(const std::string& a) {
  int parts = 0;
  std::size_t i = 0;
  for (;;) {
    const std::size_t j = a.find('.', i);
    const std::string part = a.substr(i, j == std::string::npos ? std::string::npos : j - i);
    if (part.empty() || part.size() > 3 || part.find_first_not_of("0123456789") != std::string::npos ||
        std::stoi(part) > 255)
      return false;
    ++parts;
    if (j == std::string::npos) break;
    i = j + 1;
  }
  return parts == 4;
}

}  // namespace

bool parse_decimal(const std::string& text, std::uint64_t& out) {
  if (text.empty() || text.size() > 20 || text.find_first_not_of("0123456789") != std::string::npos) return false;
  if (text.size() > 1 && text[0] == '0') return false;  // "010": octal in YAML 1.1, decimal in 1.2
  std::uint64_t v = 0;
  for (char c : text) {
    const std::uint64_t d = static_cast<std::uint64_t>(c - '0');
    if (v > (std::numeric_limits<std::uint64_t>::max() - d) / 10) return false;
    v = v * 10 + d;
  }
  out = v;
  return true;
}

std::vector<std::string> parse_peers(const std::string& peers) {
  std::vector<std::string> out;
  if (peers.empty()) return out;
  std::size_t i = 0;
  for (;;) {
    const std::size_t j = peers.find(',', i);
    const std::string peer = peers.substr(i, j == std::string::npos ? std::string::npos : j - i);
    if (!ipv4(peer)) throw ScenarioError("'" + peer + "' is not an IPv4 address (a.b.c.d, comma-separated)");
    out.push_back(peer);
    if (j == std::string::npos) break;
    i = j + 1;
  }
  return out;
}

bool parse_host_port(const std::string& text, std::string& ip, int& port) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos) return false;
  const std::string host = text.substr(0, colon), p = text.substr(colon + 1);
  std::uint64_t v = 0;
  if (!ipv4(host) || !parse_decimal(p, v) || v < 1 || v > 65535) return false;
  ip = host;
  port = static_cast<int>(v);
  return true;
}

Scenario load_scenario_string(const std::string& yaml, const std::string& name) { return load_yaml(yaml, name); }

Scenario load_scenario_file(const std::string& path) {
  std::string text;
  try {
    text = read_file(path, "scenario file", kMaxScenarioBytes);
  } catch (const FileReadError& e) {
    throw ScenarioError(e.what());
  }
  return load_yaml(text, path);
}

void apply_override(Scenario& s, const std::string& assignment) {
  const std::string where = "--set " + assignment;
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) throw ScenarioError(where + ": expected KEY=VALUE");
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  const Field* f = find_field(key);
  if (!f) throw ScenarioError(where + ": unknown key '" + key + "'" + did_you_mean(key, key_names()));
  YAML::Node n;
  try {
    n = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(where + ": key '" + key + "': malformed value: " + e.msg);
  }
  set_field(s, *f, n, where);
  s.origin[key] = where;
}

double auto_heartbeat_period(int agents) { return std::clamp(0.005 * agents, 0.05, 0.5); }

Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides) {
  Scenario s = path.empty() ? Scenario{} : load_scenario_file(path);
  for (const auto& o : overrides) apply_override(s, o);
  s.validate();
  if (s.network.heartbeat_period == 0) s.network.heartbeat_period = auto_heartbeat_period(s.agents.count);
  return s;
}

void Scenario::validate() const {
  auto where = [this](const std::string& key) {
    auto it = origin.find(key);
    return it == origin.end() ? std::string("default") : it->second;
  };
  for (const auto& f : fields()) {
    if (f.kind != Kind::Double && f.kind != Kind::Int) continue;
    const double v = f.kind == Kind::Double ? f.dbl.cget(*this) : f.integer.cget(*this);
    const Range& r = f.range;
    const bool low_bad = r.lo_open ? !(v > r.lo) : !(v >= r.lo);
    const bool high_bad = r.hi_open ? !(v < r.hi) : !(v <= r.hi);
    if (low_bad || high_bad) fail(where(f.key), f.key, "value " + fmt(v) + " out of range (must be " + bounds_of(r) + ")");
  }
  if (network.heartbeat_period != 0 && network.heartbeat_period < 0.001)
    fail(where("network.heartbeat_period"), "network.heartbeat_period",
         "value " + fmt(network.heartbeat_period) + " out of range (must be 0, the default for the fleet's size, or 0.001 .. 10)");
  if (!(reward.c1_T > reward.c2_T))
    fail(where("reward.c1_T"), "reward.c1_T",
         "value " + fmt(reward.c1_T) + " must be greater than reward.c2_T = " + fmt(reward.c2_T));
  // (3.13) in doubles first: a huge area must not overflow the integer conversion.
  const double kd = std::ceil(area.height / (std::sqrt(2.0) * sensing_radius));
  const double ld = std::ceil(area.width / (std::sqrt(2.0) * sensing_radius));
  const std::string size = fmt(area.width) + " x " + fmt(area.height) + " m area";
  if (kd < 2 || ld < 2)
    fail(where("sensing.radius"), "sensing.radius",
         "value " + fmt(sensing_radius) + " too large for a " + size + " (gives a " + fmt(kd) + " x " + fmt(ld) +
             " γ map; at least 2 x 2 is needed)");
  if (kd * ld > Grid::kMaxCells)
    fail(where("sensing.radius"), "sensing.radius",
         "value " + fmt(sensing_radius) + " too small for a " + size + ": " + fmt(kd) + " x " + fmt(ld) +
             " γ cells exceed the limit of " + std::to_string(Grid::kMaxCells));
  // (4.5): reaching a γ point means being at it. Within a twentieth of the smaller side of a
  // γ cell, the path between γ points stays what T_min (4.8) assumes; a wider tolerance
  // would let agents "reach" points they only pass near (T below T_min).
  const double cell = std::min(area.width / ld, area.height / kd);
  if (motion.epsilon > cell / 20)
    fail(where("motion.epsilon"), "motion.epsilon",
         "value " + fmt(motion.epsilon) + " too large for γ cells of " + fmt(cell) + " m (must be <= " +
             fmt(cell / 20) + ", a twentieth of the cell side)");
  // The time-out in ticks: an episode that could run longer is refused.
  {
    const Grid g(area.width, area.height, sensing_radius);
    const double timeout = episode.timeout_factor * agents.count * t_min(g, agents.count, motion.v_max);
    const double ticks = timeout / motion.dt;
    if (ticks > static_cast<double>(kMaxEpisodeTicks)) {
      const std::string key = origin.count("motion.dt") ? "motion.dt" : origin.count("motion.v_max") ? "motion.v_max"
                              : origin.count("episode.timeout_factor") ? "episode.timeout_factor" : "motion.dt";
      const double v = key == "motion.dt" ? motion.dt : key == "motion.v_max" ? motion.v_max : episode.timeout_factor;
      fail(where(key), key,
           "value " + fmt(v) + ": an episode could last " + fmt(std::ceil(ticks)) + " ticks (time-out " +
               fmt(timeout) + " s over motion.dt = " + fmt(motion.dt) + " s), more than the limit of " +
               std::to_string(kMaxEpisodeTicks));
    }
  }
  // The covered-area curve's small squares: at most 2^28 bits.
  if (std::ceil(area.width / record.fine_cell) * std::ceil(area.height / record.fine_cell) > double(1 << 28))
    fail(where("record.fine_cell"), "record.fine_cell",
         "value " + fmt(record.fine_cell) + " too small for a " + size + " (more than 2^28 squares)");
  try {
    parse_peers(network.peers);
  } catch (const ScenarioError& e) {
    fail(where("network.peers"), "network.peers", e.what());
  }
  {
    std::string ip;
    int port = 0;
    // IPv4:PORT, or IPv4:PORT@PREFIX: a secured server's GUID prefix (docs/security.md).
    const std::string& ds = network.discovery_server;
    const std::size_t at = ds.find('@');
    const std::string prefix = at == std::string::npos ? std::string() : ds.substr(at + 1);
    bool prefix_ok = prefix.size() == 35;
    for (std::size_t k = 0; prefix_ok && k < prefix.size(); ++k)
      prefix_ok = k % 3 == 2 ? prefix[k] == '.' : std::isxdigit(static_cast<unsigned char>(prefix[k])) != 0;
    if (!ds.empty() && (!parse_host_port(ds.substr(0, at), ip, port) || (at != std::string::npos && !prefix_ok)))
      fail(where("network.discovery_server"), "network.discovery_server",
           "'" + ds + "' is not IPv4:PORT or IPv4:PORT@PREFIX (12 dotted hex bytes)");
  }
  if (safety.enabled && motion.speed_limit != SpeedLimit::Clamp)
    fail(where("safety.enabled"), "safety.enabled",
         "true needs motion.speed_limit: clamp (the layer's guarantee rests on |v| <= motion.v_max)");
  // faults.*: agents that exist, windows and groups that make sense.
  {
    const int n = agents.count;
    auto agent_ok = [n](int a) { return a >= 0 && a < n; };
    for (std::size_t i = 0; i < faults.links.size(); ++i) {
      const LinkFault& l = faults.links[i];
      const std::string item = "faults.links[" + std::to_string(i) + "]";
      if (l.from != -1 && !agent_ok(l.from))
        fail(where("faults.links"), item + ".from", "agent " + std::to_string(l.from) + " does not exist (agents.count = " + std::to_string(n) + ")");
      if (l.to != -1 && !agent_ok(l.to))
        fail(where("faults.links"), item + ".to", "agent " + std::to_string(l.to) + " does not exist (agents.count = " + std::to_string(n) + ")");
      if (l.from != -1 && l.from == l.to) fail(where("faults.links"), item, "a link from agent " + std::to_string(l.from) + " to itself");
    }
    for (std::size_t i = 0; i < faults.partitions.size(); ++i) {
      const std::string item = "faults.partitions[" + std::to_string(i) + "].groups";
      std::set<int> seen;
      for (const auto& g : faults.partitions[i].groups)
        for (int a : g) {
          if (!agent_ok(a)) fail(where("faults.partitions"), item, "agent " + std::to_string(a) + " does not exist (agents.count = " + std::to_string(n) + ")");
          if (!seen.insert(a).second) fail(where("faults.partitions"), item, "agent " + std::to_string(a) + " is in two groups");
        }
    }
    // A kill or stall after the time-out never happens (and its tick would not fit an int).
    const Grid g(area.width, area.height, sensing_radius);
    const double timeout = episode.timeout_factor * agents.count * t_min(g, agents.count, motion.v_max);
    for (std::size_t i = 0; i < faults.processes.size(); ++i) {
      const ProcessFault& f = faults.processes[i];
      const std::string item = "faults.processes[" + std::to_string(i) + "]";
      if (f.role == FaultRole::Agent && !agent_ok(f.agent))
        fail(where("faults.processes"), item + ".agent", "agent " + std::to_string(f.agent) + " does not exist (agents.count = " + std::to_string(n) + ")");
      if (f.kind != ProcessFaultKind::Restart && !(f.time <= timeout))
        fail(where("faults.processes"), item + (f.kind == ProcessFaultKind::Kill ? ".kill.time" : ".stall.time"),
             fmt(f.time) + " s is after the episode's time-out (" + fmt(timeout) + " s): it would never happen");
      if (f.kind == ProcessFaultKind::Restart) {
        bool killed_before = false;
        for (const ProcessFault& k : faults.processes)
          killed_before = killed_before || (k.kind == ProcessFaultKind::Kill && k.role == FaultRole::Agent &&
                                            k.agent == f.agent && k.episode < f.episode);
        if (!killed_before)
          fail(where("faults.processes"), item + ".restart",
               "agent " + std::to_string(f.agent) + " is not killed in an episode before " + std::to_string(f.episode));
      }
    }
  }
  const auto& p = agents.initial_positions;
  if (!p.empty()) {
    if (static_cast<int>(p.size()) != agents.count)
      fail(where("agents.initial_positions"), "agents.initial_positions",
           std::to_string(p.size()) + " positions given but agents.count = " + std::to_string(agents.count));
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (!(p[i].x() >= 0 && p[i].x() <= area.width && p[i].y() >= 0 && p[i].y() <= area.height))
        fail(where("agents.initial_positions"), "agents.initial_positions[" + std::to_string(i) + "]",
             "value [" + fmt(p[i].x()) + ", " + fmt(p[i].y()) + "] outside the area [0, " + fmt(area.width) +
                 "] x [0, " + fmt(area.height) + "]");
    }
  } else {
    // Random starts must be placeable: demand that the separation discs cover at most a
    // quarter of the area, so rejection sampling ends quickly.
    const double r = agents.min_start_separation / 2.0;
    if (agents.count * M_PI * r * r > 0.25 * area.width * area.height)
      fail(where("agents.min_start_separation"), "agents.min_start_separation",
           "value " + fmt(agents.min_start_separation) + " too large to place " + std::to_string(agents.count) +
               " agents at random in the area");
  }
}

const char* scope_name(KeyScope s) {
  switch (s) {
    case KeyScope::World: return "world";
    case KeyScope::Run: return "run";
    case KeyScope::Deployment: return "deployment";
  }
  return "?";
}

std::vector<KeyInfo> scenario_keys() {
  std::vector<KeyInfo> out;
  const Scenario s;
  for (const auto& f : fields()) {
    std::string v, b;
    switch (f.kind) {
      case Kind::Double: v = fmt(f.dbl.cget(s)); b = bounds_of(f.range); break;
      case Kind::Int: v = std::to_string(f.integer.cget(s)); b = bounds_of(f.range) + ", integer"; break;
      case Kind::Seed: v = std::to_string(f.seed.cget(s)); b = ">= 0 and < 2^64, decimal"; break;
      case Kind::Choice:
        v = f.choices[static_cast<std::size_t>(f.get_choice(s))];
        for (const char* c : f.choices) b += (b.empty() ? "" : " | ") + std::string(c);
        break;
      case Kind::Points: v = "random"; b = "N points in [0, m] x [0, n]"; break;
      case Kind::String: v = "\"" + f.str.cget(s) + "\""; b = "text"; break;
      case Kind::Custom: v = f.show_value(s); b = "a list (docs/faults.md)"; break;
    }
    out.push_back({f.key, v, b, f.doc, scope_name(f.scope)});
  }
  return out;
}

std::vector<std::string> scenario_rules() {
  return {
      "reward.c1_T > reward.c2_T",
      "the γ map (3.13) has at least 2 x 2 and at most " + std::to_string(Grid::kMaxCells) + " cells",
      "motion.epsilon <= a twentieth of the smaller side of a γ cell (0.3125 m for the paper)",
      "an episode's time-out, episode.timeout_factor * N * T_min / motion.dt, is at most " +
          std::to_string(kMaxEpisodeTicks) + " ticks",
      "the covered-area curve has at most 2^28 squares of record.fine_cell",
      "agents.initial_positions: exactly agents.count points, inside the area",
      "random starts: agents.count discs of diameter agents.min_start_separation cover at most a quarter of the area",
      "network.peers: dotted IPv4 addresses, comma-separated; network.discovery_server: IPv4:PORT",
      "faults.*: agent ids below agents.count, no link from an agent to itself, an agent in one partition group at "
      "most, windows that end after they start, a restart only after a kill of that agent in an earlier episode, a "
      "kill or stall no later than the episode's time-out",
  };
}

namespace {
std::string value_text(const Field& f, const Scenario& s) {
  switch (f.kind) {
    case Kind::Double: return fmt(f.dbl.cget(s));
    case Kind::Int: return std::to_string(f.integer.cget(s));
    case Kind::Seed: return std::to_string(f.seed.cget(s));
    case Kind::Choice: return f.choices[static_cast<std::size_t>(f.get_choice(s))];
    case Kind::String: return f.str.cget(s);
    case Kind::Custom: return f.show_value(s);
    case Kind::Points: {
      std::string o;
      for (const auto& p : f.points.cget(s)) o += (o.empty() ? "" : ", ") + ("[" + fmt(p.x()) + ", " + fmt(p.y()) + "]");
      return "[" + o + "]";
    }
  }
  return "";
}
}  // namespace

std::vector<std::pair<std::string, std::string>> key_values(const Scenario& s) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& f : fields()) out.emplace_back(f.key, value_text(f, s));
  return out;
}

std::vector<std::string> contract_values(const Scenario& s) {
  std::vector<std::string> out;
  for (const auto& f : fields())
    if (f.scope != Scope::Deployment) out.push_back(std::string(f.key) + "=" + value_text(f, s));
  return out;
}

std::uint64_t scenario_hash(const Scenario& s) {
  std::uint64_t h = 0x5ce7a410ULL;
  auto mix = [&h](std::uint64_t v) { h = splitmix64(h ^ v); };
  auto bits = [](double d) {
    std::uint64_t b;
    std::memcpy(&b, &d, sizeof b);
    return b;
  };
  for (const auto& f : fields()) {
    // Only the keys of the world a Q-table is learned in (KeyScope::World).
    if (f.scope != Scope::World) continue;
    if (f.hash) {
      f.hash(s, mix);
      continue;
    }
    switch (f.kind) {
      case Kind::Double: mix(bits(f.dbl.cget(s))); break;
      case Kind::Int: mix(static_cast<std::uint64_t>(f.integer.cget(s))); break;
      case Kind::Seed: break;  // the seed picks a run, not a scenario
      case Kind::Choice: mix(static_cast<std::uint64_t>(f.get_choice(s))); break;
      case Kind::String:
        mix(f.str.cget(s).size());
        for (unsigned char c : f.str.cget(s)) mix(c);
        break;
      case Kind::Custom: break;  // every custom key hashes itself (above)
      case Kind::Points:
        mix(f.points.cget(s).size());
        for (const auto& p : f.points.cget(s)) {
          mix(bits(p.x()));
          mix(bits(p.y()));
        }
        break;
    }
  }
  return h;
}

}  // namespace uavcov
