#include "uavcov/scenario.h"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

#include "uavcov/grid.h"
#include "uavcov/rng.h"

namespace uavcov {
namespace {

// ---------------------------------------------------------------- the key table
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;  // value must be > lo rather than >= lo
  bool hi_open = false;
};

enum class Kind { Double, Int, Seed, Choice, Points, String };

struct Field {
  Field(const char* k, Kind kd, const char* d, Range r) : key(k), kind(kd), doc(d), range(r) {}
  const char* key;
  Kind kind;
  const char* doc;
  Range range;
  std::function<double&(Scenario&)> dbl;
  std::function<int&(Scenario&)> integer;
  std::function<std::uint64_t&(Scenario&)> seed;
  // Choice fields: the allowed names and accessors by name.
  std::vector<const char*> choices;
  std::function<void(Scenario&, int)> set_choice;
  std::function<int(const Scenario&)> get_choice;
  std::function<std::vector<Vec2>&(Scenario&)> points;
  std::function<std::string&(Scenario&)> str;
};

Range gt(double lo) { return Range{lo, std::numeric_limits<double>::infinity(), true, false}; }
Range ge(double lo) { return Range{lo, std::numeric_limits<double>::infinity(), false, false}; }
Range open01() { return Range{0.0, 1.0, true, true}; }
Range any() { return Range{}; }

Field dbl(const char* key, const char* doc, Range r, std::function<double&(Scenario&)> f) {
  Field x(key, Kind::Double, doc, r);
  x.dbl = std::move(f);
  return x;
}

Field text(const char* key, const char* doc, std::function<std::string&(Scenario&)> f) {
  Field x(key, Kind::String, doc, any());
  x.str = std::move(f);
  return x;
}

Field integer(const char* key, const char* doc, Range r, std::function<int&(Scenario&)> f) {
  Field x(key, Kind::Int, doc, r);
  x.integer = std::move(f);
  return x;
}

template <typename E>
Field choice(const char* key, const char* doc, std::vector<const char*> names,
             std::function<E&(Scenario&)> f) {
  Field x(key, Kind::Choice, doc, any());
  x.choices = std::move(names);
  x.set_choice = [f](Scenario& s, int v) { f(s) = static_cast<E>(v); };
  x.get_choice = [f](const Scenario& s) { return static_cast<int>(f(const_cast<Scenario&>(s))); };
  return x;
}

const std::vector<Field>& fields() {
  static const std::vector<Field> table = [] {
    std::vector<Field> t;
    {
      Field f("seed", Kind::Seed, "run seed: initial positions, per-agent streams", any());
      f.seed = [](Scenario& s) -> std::uint64_t& { return s.seed; };
      t.push_back(f);
    }
    t.push_back(dbl("area.width", "m, horizontal side m", gt(0), [](Scenario& s) -> double& { return s.area.width; }));
    t.push_back(dbl("area.height", "n, vertical side n", gt(0), [](Scenario& s) -> double& { return s.area.height; }));
    t.push_back(integer("agents.count", "N, number of UAVs", Range{1, 1000},
                        [](Scenario& s) -> int& { return s.agents.count; }));
    {
      Field f("agents.initial_positions", Kind::Points, "list of [x, y] in m; random if absent", any());
      f.points = [](Scenario& s) -> std::vector<Vec2>& { return s.agents.initial_positions; };
      t.push_back(f);
    }
    t.push_back(dbl("agents.min_start_separation", "m, random starts are at least this far apart", ge(0),
                    [](Scenario& s) -> double& { return s.agents.min_start_separation; }));
    t.push_back(dbl("sensing.radius", "m, perceived radius r_s", gt(0), [](Scenario& s) -> double& { return s.sensing_radius; }));
    t.push_back(dbl("comm.radius", "m, communication distance r_c", ge(0), [](Scenario& s) -> double& { return s.comm_radius; }));
    t.push_back(dbl("motion.dt", "s, time step", gt(0), [](Scenario& s) -> double& { return s.motion.dt; }));
    t.push_back(dbl("motion.v_max", "m/s, |v_max|", gt(0), [](Scenario& s) -> double& { return s.motion.v_max; }));
    t.push_back(dbl("motion.d", "m, avoidance distance d", gt(0), [](Scenario& s) -> double& { return s.motion.d; }));
    t.push_back(dbl("motion.h", "bump function parameter h", open01(), [](Scenario& s) -> double& { return s.motion.h; }));
    t.push_back(dbl("motion.c_alpha", "repulsion gain c^alpha", ge(0), [](Scenario& s) -> double& { return s.motion.c_alpha; }));
    t.push_back(dbl("motion.c1_gamma", "PD proportional gain c1^gamma", gt(0), [](Scenario& s) -> double& { return s.motion.c1_gamma; }));
    t.push_back(dbl("motion.c2_gamma", "PD derivative gain c2^gamma", ge(0), [](Scenario& s) -> double& { return s.motion.c2_gamma; }));
    t.push_back(dbl("motion.epsilon", "m, reach tolerance (4.5)", gt(0), [](Scenario& s) -> double& { return s.motion.epsilon; }));
    t.push_back(choice<SpeedLimit>("motion.speed_limit", "clamp: |v| <= v_max after (3.2); none: no limit",
                                   {"clamp", "none"}, [](Scenario& s) -> SpeedLimit& { return s.motion.speed_limit; }));
    t.push_back(choice<BumpArgument>("motion.bump_argument", "sigma: rho_h(z/d_sigma); literal: rho_h(z/d)",
                                     {"sigma", "literal"}, [](Scenario& s) -> BumpArgument& { return s.motion.bump_argument; }));
    t.push_back(dbl("reward.r_ref", "maximum episodic reward", gt(0), [](Scenario& s) -> double& { return s.reward.r_ref; }));
    t.push_back(dbl("reward.c_r", "repeat penalty growth c_r", ge(0), [](Scenario& s) -> double& { return s.reward.c_r; }));
    t.push_back(dbl("reward.c1_T", "R(T) = 0 above c1_T * T_min", gt(1), [](Scenario& s) -> double& { return s.reward.c1_T; }));
    t.push_back(dbl("reward.c2_T", "R(T) = r_ref at or below c2_T * T_min", gt(1), [](Scenario& s) -> double& { return s.reward.c2_T; }));
    t.push_back(dbl("reward.diagonal", "reward of a diagonal move to an uncovered point", any(),
                    [](Scenario& s) -> double& { return s.reward.diagonal; }));
    t.push_back(dbl("reward.repeat", "base of the repeat penalty", any(), [](Scenario& s) -> double& { return s.reward.repeat; }));
    t.push_back(choice<RewardTiming>("reward.timing",
                                     "step reward looked up when the target is reached (arrival) or chosen (choice)",
                                     {"arrival", "choice"}, [](Scenario& s) -> RewardTiming& { return s.reward.timing; }));
    t.push_back(dbl("episode.init_time", "s added to T (thesis: 0.3)", ge(0), [](Scenario& s) -> double& { return s.episode.init_time; }));
    t.push_back(dbl("episode.timeout_factor", "stop once T > factor * N * T_min", gt(0),
                    [](Scenario& s) -> double& { return s.episode.timeout_factor; }));
    t.push_back(choice<TieBreak>("decision.tie_break", "equal Q-values: lowest or highest action number",
                                 {"lowest_action", "highest_action"}, [](Scenario& s) -> TieBreak& { return s.decision.tie_break; }));
    t.push_back(choice<ConflictRule>("decision.conflict_rule",
                                     "same next point: closer agent keeps it (ties: lower id), or lower id keeps it",
                                     {"closer", "lower_id"}, [](Scenario& s) -> ConflictRule& { return s.decision.conflict_rule; }));
    t.push_back(dbl("mcq.alpha", "MC-Q learning rate alpha", Range{0, 1, true, false},
                    [](Scenario& s) -> double& { return s.mcq.alpha; }));
    t.push_back(dbl("mcq.gamma", "MC-Q discount gamma", Range{0, 1}, [](Scenario& s) -> double& { return s.mcq.gamma; }));
    t.push_back(dbl("mcq.w", "MC-Q cooperative weight w (5.2)", Range{0, 1}, [](Scenario& s) -> double& { return s.mcq.w; }));
    t.push_back(dbl("mcq.backprop_below_rc", "m, Algorithm 3 back-propagation when r_c is below this", ge(0),
                    [](Scenario& s) -> double& { return s.mcq.backprop_below_rc; }));
    t.push_back(dbl("miq.p_start", "MI-Q exploration P_start", Range{0, 1}, [](Scenario& s) -> double& { return s.miq.p_start; }));
    t.push_back(dbl("miq.p_stop", "MI-Q exploration P_stop", Range{0, 1}, [](Scenario& s) -> double& { return s.miq.p_stop; }));
    t.push_back(dbl("miq.lambda_d", "MI-Q decay lambda_d per simulated tick", ge(0),
                    [](Scenario& s) -> double& { return s.miq.lambda_d; }));
    t.push_back(integer("mcq.episodes", "MC-Q N_T, maximum training episodes", Range{1, 1e9},
                        [](Scenario& s) -> int& { return s.mcq.episodes; }));
    t.push_back(integer("miq.episodes", "MI-Q N_T, maximum training episodes", Range{1, 1e9},
                        [](Scenario& s) -> int& { return s.miq.episodes; }));
    t.push_back(integer("training.stop_unchanged", "stop when T is unchanged for this many episodes; 0: never",
                        Range{0, 1e9}, [](Scenario& s) -> int& { return s.training.stop_unchanged; }));
    t.push_back(integer("training.checkpoint_every", "episodes between checkpoints with --save; 0: at the end",
                        Range{0, 1e9}, [](Scenario& s) -> int& { return s.training.checkpoint_every; }));
    t.push_back(choice<Transport>("network.transport", "shm_udp: shared memory and UDPv4; udp: UDPv4 only",
                                  {"shm_udp", "udp"}, [](Scenario& s) -> Transport& { return s.network.transport; }));
    t.push_back(text("network.peers", "comma-separated IPv4 initial peers; empty: multicast discovery",
                     [](Scenario& s) -> std::string& { return s.network.peers; }));
    t.push_back(text("network.discovery_server", "IP:PORT of a Fast DDS discovery server; empty: none",
                     [](Scenario& s) -> std::string& { return s.network.discovery_server; }));
    t.push_back(integer("network.max_initial_peers", "participants tried per peer address", Range{1, 120},
                        [](Scenario& s) -> int& { return s.network.max_initial_peers; }));
    t.push_back(dbl("network.deadline", "s of wall time before a silent process is called dead", gt(0),
                    [](Scenario& s) -> double& { return s.network.deadline; }));
    t.push_back(dbl("network.discovery_timeout", "s of wall time to wait for every process to appear", gt(0),
                    [](Scenario& s) -> double& { return s.network.discovery_timeout; }));
    t.push_back(dbl("record.fine_cell", "m, small-square side of the covered-area curve", gt(0),
                    [](Scenario& s) -> double& { return s.record.fine_cell; }));
    t.push_back(dbl("record.near_miss", "m, ticks with two agents closer than this are counted", ge(0),
                    [](Scenario& s) -> double& { return s.record.near_miss; }));
    return t;
  }();
  return table;
}

const Field* find_field(const std::string& key) {
  for (const auto& f : fields())
    if (key == f.key) return &f;
  return nullptr;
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
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE)
    fail(where, key, "expected an integer, got " + show(n));
  return v;
}

void set_field(Scenario& s, const Field& f, const YAML::Node& n, const std::string& where) {
  const std::string key = f.key;
  switch (f.kind) {
    case Kind::Double:
      f.dbl(s) = parse_double(n, where, key);
      break;
    case Kind::Int: {
      const long long v = parse_integer(n, where, key);
      if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
        fail(where, key, "integer out of range: " + show(n));
      f.integer(s) = static_cast<int>(v);
      break;
    }
    case Kind::Seed: {
      if (!n.IsScalar()) fail(where, key, "expected a non-negative integer, got " + show(n));
      const std::string& str = n.Scalar();
      char* end = nullptr;
      errno = 0;
      const unsigned long long v = std::strtoull(str.c_str(), &end, 0);
      if (str.empty() || str[0] == '-' || end != str.c_str() + str.size() || errno == ERANGE)
        fail(where, key, "expected a non-negative integer, got " + show(n));
      f.seed(s) = v;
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
      if (!n.IsScalar()) fail(where, key, "expected a string, got " + show(n));
      f.str(s) = n.Scalar();
      break;
    case Kind::Points: {
      std::vector<Vec2> pts;
      if (n.IsNull()) {
        f.points(s).clear();
        break;
      }
      if (!n.IsSequence()) fail(where, key, "expected a list of [x, y] pairs, got " + show(n));
      for (std::size_t i = 0; i < n.size(); ++i) {
        const YAML::Node p = n[i];
        const std::string item = key + "[" + std::to_string(i) + "]";
        if (!p.IsSequence() || p.size() != 2) fail(where, item, "expected [x, y], got " + show(p));
        pts.emplace_back(parse_double(p[0], where, item), parse_double(p[1], where, item));
      }
      f.points(s) = std::move(pts);
      break;
    }
  }
}

void walk(Scenario& s, const YAML::Node& node, const std::string& prefix, const std::string& file) {
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string where = mark_of(file, it->first.Mark());
    if (!it->first.IsScalar()) throw ScenarioError(where + ": keys must be plain names, got " + show(it->first));
    const std::string key = prefix.empty() ? it->first.Scalar() : prefix + "." + it->first.Scalar();
    if (const Field* f = find_field(key)) {
      set_field(s, *f, it->second, mark_of(file, it->second.Mark()));
      s.origin[key] = mark_of(file, it->second.Mark());
    } else if (is_section(key)) {
      if (!it->second.IsMap()) fail(where, key, "expected a section (a map of keys), got " + show(it->second));
      walk(s, it->second, key, file);
    } else {
      throw ScenarioError(where + ": unknown key '" + key + "'");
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

}  // namespace

Scenario load_scenario_string(const std::string& yaml, const std::string& name) { return load_yaml(yaml, name); }

Scenario load_scenario_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path + ": cannot open scenario file: " + std::strerror(errno));
  std::ostringstream buf;
  buf << in.rdbuf();
  if (in.bad()) throw ScenarioError(path + ": cannot read scenario file");
  return load_yaml(buf.str(), path);
}

void apply_override(Scenario& s, const std::string& assignment) {
  const std::string where = "--set " + assignment;
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) throw ScenarioError(where + ": expected KEY=VALUE");
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  const Field* f = find_field(key);
  if (!f) throw ScenarioError(where + ": unknown key '" + key + "'");
  YAML::Node n;
  try {
    n = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(where + ": key '" + key + "': malformed value: " + e.msg);
  }
  set_field(s, *f, n, where);
  s.origin[key] = where;
}

Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides) {
  Scenario s = path.empty() ? Scenario{} : load_scenario_file(path);
  for (const auto& o : overrides) apply_override(s, o);
  s.validate();
  return s;
}

void Scenario::validate() const {
  Scenario& self = const_cast<Scenario&>(*this);  // accessors are non-const; nothing is written
  auto where = [this](const std::string& key) {
    auto it = origin.find(key);
    return it == origin.end() ? std::string("default") : it->second;
  };
  for (const auto& f : fields()) {
    if (f.kind != Kind::Double && f.kind != Kind::Int) continue;
    const double v = f.kind == Kind::Double ? f.dbl(self) : f.integer(self);
    const Range& r = f.range;
    const bool low_bad = r.lo_open ? !(v > r.lo) : !(v >= r.lo);
    const bool high_bad = r.hi_open ? !(v < r.hi) : !(v <= r.hi);
    if (low_bad || high_bad) {
      std::ostringstream need;
      if (std::isfinite(r.lo)) need << (r.lo_open ? "> " : ">= ") << fmt(r.lo);
      if (std::isfinite(r.lo) && std::isfinite(r.hi)) need << " and ";
      if (std::isfinite(r.hi)) need << (r.hi_open ? "< " : "<= ") << fmt(r.hi);
      fail(where(f.key), f.key, "value " + fmt(v) + " out of range (must be " + need.str() + ")");
    }
  }
  if (!(reward.c1_T > reward.c2_T))
    fail(where("reward.c1_T"), "reward.c1_T",
         "value " + fmt(reward.c1_T) + " must be greater than reward.c2_T = " + fmt(reward.c2_T));
  // r_s too large: a side of one γ cell would be the whole area, there is nothing to plan.
  const int k = static_cast<int>(std::ceil(area.height / (std::sqrt(2.0) * sensing_radius)));
  const int l = static_cast<int>(std::ceil(area.width / (std::sqrt(2.0) * sensing_radius)));
  if (k < 2 || l < 2)
    fail(where("sensing.radius"), "sensing.radius",
         "value " + fmt(sensing_radius) + " too large for a " + fmt(area.width) + " x " + fmt(area.height) +
             " m area (gives a " + std::to_string(k) + " x " + std::to_string(l) +
             " γ map; at least 2 x 2 is needed)");
  if (static_cast<long long>(k) * l > Grid::kMaxCells)
    fail(where("sensing.radius"), "sensing.radius",
         "value " + fmt(sensing_radius) + " too small: " + std::to_string(k) + " x " + std::to_string(l) +
             " γ cells exceed the limit of " + std::to_string(Grid::kMaxCells));
  // network.peers: comma-separated dotted IPv4 addresses; discovery_server: IPv4:PORT.
  auto ipv4 = [](const std::string& a) {
    int parts = 0;
    std::size_t i = 0;
    while (i <= a.size()) {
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
  };
  {
    std::size_t i = 0;
    const std::string& peers = network.peers;
    while (!peers.empty() && i <= peers.size()) {
      const std::size_t j = peers.find(',', i);
      const std::string peer = peers.substr(i, j == std::string::npos ? std::string::npos : j - i);
      if (!ipv4(peer))
        fail(where("network.peers"), "network.peers", "'" + peer + "' is not an IPv4 address (a.b.c.d, comma-separated)");
      if (j == std::string::npos) break;
      i = j + 1;
    }
    const std::string& ds = network.discovery_server;
    if (!ds.empty()) {
      const auto colon = ds.rfind(':');
      const std::string port = colon == std::string::npos ? "" : ds.substr(colon + 1);
      if (colon == std::string::npos || !ipv4(ds.substr(0, colon)) || port.empty() ||
          port.find_first_not_of("0123456789") != std::string::npos || port.size() > 5 || std::stoi(port) > 65535)
        fail(where("network.discovery_server"), "network.discovery_server", "'" + ds + "' is not IPv4:PORT");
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

std::vector<KeyInfo> scenario_keys() {
  std::vector<KeyInfo> out;
  Scenario s;
  for (const auto& f : fields()) {
    std::string v;
    switch (f.kind) {
      case Kind::Double: v = fmt(f.dbl(s)); break;
      case Kind::Int: v = std::to_string(f.integer(s)); break;
      case Kind::Seed: v = std::to_string(f.seed(s)); break;
      case Kind::Choice: v = f.choices[static_cast<std::size_t>(f.get_choice(s))]; break;
      case Kind::Points: v = "random"; break;
      case Kind::String: v = "\"" + f.str(s) + "\""; break;
    }
    out.push_back({f.key, v, f.doc});
  }
  return out;
}

std::uint64_t scenario_hash(const Scenario& sc) {
  Scenario& s = const_cast<Scenario&>(sc);
  std::uint64_t h = 0x5ce7a410ULL;
  auto mix = [&h](std::uint64_t v) { h = splitmix64(h ^ v); };
  for (const auto& f : fields()) {
    // Learning parameters, training limits and recording do not change the world a Q-table
    // was learned in; they stay out of the hash.
    const std::string key = f.key;
    if (key.rfind("mcq.", 0) == 0 || key.rfind("miq.", 0) == 0 || key.rfind("training.", 0) == 0 ||
        key.rfind("record.", 0) == 0 || key.rfind("network.", 0) == 0)
      continue;
    switch (f.kind) {
      case Kind::Double: {
        std::uint64_t b;
        std::memcpy(&b, &f.dbl(s), sizeof b);
        mix(b);
        break;
      }
      case Kind::Int: mix(static_cast<std::uint64_t>(f.integer(s))); break;
      case Kind::Seed: break;  // the seed picks a run, not a scenario
      case Kind::Choice: mix(static_cast<std::uint64_t>(f.get_choice(s))); break;
      case Kind::String: break;  // only network.* so far, outside the hash
      case Kind::Points:
        mix(f.points(s).size());
        for (const auto& p : f.points(s)) {
          std::uint64_t b[2];
          std::memcpy(&b[0], &p.x(), 8);
          std::memcpy(&b[1], &p.y(), 8);
          mix(b[0]);
          mix(b[1]);
        }
        break;
    }
  }
  return h;
}

}  // namespace uavcov
