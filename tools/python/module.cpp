// `import uavcov` (docs/python.md): the in-process engine of common/ for Python, through
// Debian's pybind11. Results are the CLI's own JSON (the same functions make it, commands.h)
// as dicts, with NumPy arrays for what is per tick; Q-tables in the project's file format
// (persist.h) as NumPy arrays. Runs release the GIL. The fleet's bus for outside agents: fleet.cpp.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli.h"
#include "commands.h"
#include "env.h"
#include "module.h"
#include "uavcov/dds/trust.h"
#include "uavcov/eval.h"
#include "uavcov/persist.h"
#include "uavcov/report.h"
#include "uavcov/rng.h"
#include "uavcov/training.h"

namespace py = pybind11;
using namespace uavcov;
using uavcov::pymod::PyPolicy;
using uavcov::pymod::PyScenario;
using uavcov::pymod::observation_of;

namespace {

PyScenario make_scenario(const std::optional<std::string>& path, const std::vector<std::string>& overrides,
                         const std::optional<std::string>& seed) {
  PyScenario p;
  p.common.scenario = path.value_or("");
  p.common.sets = overrides;
  p.common.seed = seed.value_or("");
  if (!p.common.seed.empty()) {
    std::uint64_t v = 0;
    if (!parse_decimal(p.common.seed, v))
      throw ScenarioError("seed '" + p.common.seed + "' is not a decimal count (0, 1, 2, ...; no sign, no leading zero)");
  }
  p.s = p.common.load();
  return p;
}

py::object to_python(const nlohmann::json& j) {
  // Not cached in a static: it would outlive the interpreter.
  return py::module_::import("json").attr("loads")(j.dump());
}

// The per-tick records of an episode as arrays: positions (ticks, N, 2) m, targets (ticks,
// N, 2) γ row and column, covered_area (ticks,) m².
void add_records(py::dict& d, const EpisodeResult& r) {
  const std::size_t n = r.agents.size();
  const std::size_t ticks = n == 0 ? 0 : r.positions.size() / n;
  py::array_t<double> pos({ticks, n, std::size_t{2}});
  py::array_t<std::int32_t> tgt({ticks, n, std::size_t{2}});
  auto P = pos.mutable_unchecked<3>();
  auto G = tgt.mutable_unchecked<3>();
  for (std::size_t t = 0; t < ticks; ++t)
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2& p = r.positions[t * n + i];
      P(t, i, 0) = p.x();
      P(t, i, 1) = p.y();
      const Cell& c = r.targets[t * n + i];
      G(t, i, 0) = c.row;
      G(t, i, 1) = c.col;
    }
  py::array_t<double> area(r.covered_area.size());
  if (!r.covered_area.empty()) std::memcpy(area.mutable_data(), r.covered_area.data(), r.covered_area.size() * sizeof(double));
  d["positions"] = pos;
  d["targets"] = tgt;
  d["covered_area"] = area;
}

Algorithm algo_of(const std::string& name) { return parse_algorithm(name); }

// One agent's table as arrays: keys (entries, words) uint64, q (entries, 9), allowed and
// experienced (entries,) uint16 bit sets of actions 1..9 (bit a, as ActionSet), and MC-Q's
// record of where (s, a) led: next (entries, 9) int32 rows (-1 never, -2 terminal) and
// next_allowed (entries, 9) uint16. Every field of the file's rows, so tables round-trip.
py::dict table_arrays(const QTable& t) {
  const std::size_t rows = t.size(), words = static_cast<std::size_t>(t.key_words());
  py::array_t<std::uint64_t> keys({rows, words});
  py::array_t<double> q({rows, static_cast<std::size_t>(kActions)});
  py::array_t<std::uint16_t> allowed(rows), experienced(rows);
  py::array_t<std::int32_t> next({rows, static_cast<std::size_t>(kActions)});
  py::array_t<std::uint16_t> next_allowed({rows, static_cast<std::size_t>(kActions)});
  auto N = next.mutable_unchecked<2>();
  auto NA = next_allowed.mutable_unchecked<2>();
  auto K = keys.mutable_unchecked<2>();
  auto Q = q.mutable_unchecked<2>();
  auto A = allowed.mutable_unchecked<1>();
  auto E = experienced.mutable_unchecked<1>();
  for (std::size_t r = 0; r < rows; ++r) {
    const std::uint64_t* k = t.key(static_cast<std::int32_t>(r));
    for (std::size_t w = 0; w < words; ++w) K(r, w) = k[w];
    const QRow& row = t.row(static_cast<std::int32_t>(r));
    for (int a = 0; a < kActions; ++a) {
      Q(r, static_cast<std::size_t>(a)) = row.q[a];
      N(r, static_cast<std::size_t>(a)) = row.next[a];
      NA(r, static_cast<std::size_t>(a)) = row.next_allowed[a];
    }
    A(r) = row.allowed;
    E(r) = row.experienced;
  }
  py::dict d;
  d["keys"] = keys;
  d["q"] = q;
  d["allowed"] = allowed;
  d["experienced"] = experienced;
  d["next"] = next;
  d["next_allowed"] = next_allowed;
  d["checksum"] = hex64(table_checksum(t));
  return d;
}

py::dict header_dict(const QTableHeader& h) {
  py::dict d;
  d["version"] = h.version;
  d["algorithm"] = algorithm_name(h.algorithm);
  d["agent"] = h.agent;
  d["agents"] = h.agents;
  d["scenario_hash"] = hex64(h.scenario_hash);
  d["episodes"] = h.episodes;
  d["training_ticks"] = h.training_ticks;
  d["rng"] = std::vector<std::uint64_t>(h.rng.begin(), h.rng.end());
  return d;
}

}  // namespace

namespace uavcov::pymod {

// What a Python policy sees of one case-1 decision (docs/python.md, "Observations").
py::dict observation_of(const DecisionContext& c, const Grid& g, int n) {
  py::array_t<std::uint8_t> map({static_cast<py::ssize_t>(g.rows()), static_cast<py::ssize_t>(g.cols())});
  auto M = map.mutable_unchecked<2>();
  for (int r = 0; r < g.rows(); ++r)
    for (int col = 0; col < g.cols(); ++col) M(r, col) = c.map->test(g.index(Cell{r, col})) ? 1 : 0;
  py::array_t<double> pos(2);
  pos.mutable_at(0) = c.position.x();
  pos.mutable_at(1) = c.position.y();
  py::array_t<std::int32_t> cur(2);
  cur.mutable_at(0) = c.current.row;
  cur.mutable_at(1) = c.current.col;
  py::array_t<std::int32_t> nb({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(4)});
  auto NB = nb.mutable_unchecked<2>();
  for (int j = 0; j < n; ++j)
    for (int k = 0; k < 4; ++k) NB(j, k) = -1;
  for (int k = 0; k < c.neighbour_count; ++k) {
    const NeighbourView& v = c.neighbours[k];
    NB(v.id, 0) = v.current.row;
    NB(v.id, 1) = v.current.col;
    NB(v.id, 2) = v.next.row;
    NB(v.id, 3) = v.next.col;
  }
  py::array_t<std::uint8_t> mask(kActions);
  py::array_t<std::int32_t> cov(kActions);
  for (int a = 1; a <= kActions; ++a) {
    mask.mutable_at(a - 1) = c.restricted.has(a) ? 1 : 0;
    cov.mutable_at(a - 1) = (*c.coverings)[static_cast<std::size_t>(a)];
  }
  py::dict o;
  o["map"] = map;
  o["position"] = pos;
  o["current"] = cur;
  o["neighbours"] = nb;
  o["action_mask"] = mask;
  o["coverings"] = cov;
  o["tick"] = c.tick;
  return o;
}

}  // namespace uavcov::pymod

namespace {

// The step-wise environment's Python face (docs/python.md, "The environment"): PettingZoo's
// Parallel API in shape, agents named "uav_<i>", actions 1..9 (the thesis' numbering).
class PyEnv {
 public:
  PyEnv(const PyScenario& p, const std::optional<std::vector<int>>& python_agents, const std::string& others,
        const std::string& mode, double shaping)
      : p_(p), shaping_(shaping) {
    py_env::Options o;
    if (python_agents) {
      o.python_agents = *python_agents;
    } else {
      for (int i = 0; i < p.s.agents.count; ++i) o.python_agents.push_back(i);
    }
    o.others = parse_algorithm(others);
    if (mode == "untrained") o.mode = EpisodeMode::Untrained;
    else if (mode == "learning") o.mode = EpisodeMode::Learning;
    else if (mode == "greedy") o.mode = EpisodeMode::Greedy;
    else throw std::invalid_argument("mode '" + mode + "': untrained, learning or greedy");
    if (!std::isfinite(shaping)) throw std::invalid_argument("shaping: not a finite number");
    env_ = std::make_unique<py_env::Env>(p.s, o);
    for (int i : env_->options().python_agents) possible_.push_back(name(i));
    std::sort(possible_.begin(), possible_.end(), [](const std::string& a, const std::string& b) {
      return a.size() != b.size() ? a.size() < b.size() : a < b;
    });
  }
  static std::string name(int i) { return "uav_" + std::to_string(i); }
  int id_of(const std::string& agent) const {
    for (int i : env_->options().python_agents)
      if (name(i) == agent) return i;
    throw py::key_error("no agent '" + agent + "' of Python's here (possible_agents)");
  }

  py::tuple reset(const std::optional<std::uint64_t>& seed, const std::optional<py::dict>& options) {
    std::uint64_t init = 0;
    std::optional<int> episode;
    std::vector<Vec2> starts;
    if (options) {
      for (auto item : *options) {
        const std::string k = py::str(item.first);
        if (k == "init") init = item.second.cast<std::uint64_t>();
        else if (k == "episode") episode = item.second.cast<int>();
        else if (k == "starts")
          for (auto xy : item.second.cast<std::vector<std::vector<double>>>()) {
            if (xy.size() != 2) throw std::invalid_argument("options['starts']: expected [x, y] pairs");
            starts.emplace_back(xy[0], xy[1]);
          }
        else throw std::invalid_argument("reset: unknown option '" + k + "' (init, episode, starts)");
      }
    }
    if (starts.empty()) starts = initial_positions(p_.s, seed.value_or(p_.s.seed), init);
    const int ep = episode.value_or(resets_);
    ++resets_;
    last_count_.assign(static_cast<std::size_t>(p_.s.agents.count), 0);
    {
      py::gil_scoped_release free;
      env_->reset(starts, ep);
    }
    py::dict infos;
    py::dict obs = observations(infos);
    return py::make_tuple(obs, infos);
  }

  py::tuple step(const py::dict& actions) {
    std::vector<int> a;
    const auto& asked = env_->asked();
    for (const auto& q : asked) {
      const std::string n = name(q.agent);
      if (!actions.contains(n)) throw std::invalid_argument("step: no action for " + n + ", which is asked one");
      a.push_back(actions[py::str(n)].cast<int>());
    }
    for (auto item : actions) {
      const std::string n = py::str(item.first);
      bool found = false;
      for (const auto& q : asked) found = found || name(q.agent) == n;
      if (!found) throw std::invalid_argument("step: an action for " + n + ", which is asked none now (agents)");
    }
    {
      py::gil_scoped_release free;
      env_->step(a);
    }
    py::dict infos, rewards, terms, truncs;
    py::dict obs = observations(infos, &rewards, &terms, &truncs);
    return py::make_tuple(obs, rewards, terms, truncs, infos);
  }

  std::vector<std::string> agents() const {
    std::vector<std::string> out;
    for (const auto& q : env_->asked()) out.push_back(name(q.agent));
    return out;
  }
  const std::vector<std::string>& possible_agents() const { return possible_; }

  py::dict observation_space(const std::string& agent) const {
    id_of(agent);
    const Grid& g = env_->grid();
    py::dict d;
    d["map"] = py::make_tuple(py::make_tuple(g.rows(), g.cols()), "uint8");
    d["position"] = py::make_tuple(py::make_tuple(2), "float64");
    d["current"] = py::make_tuple(py::make_tuple(2), "int32");
    d["neighbours"] = py::make_tuple(py::make_tuple(p_.s.agents.count, 4), "int32");
    d["action_mask"] = py::make_tuple(py::make_tuple(kActions), "uint8");
    d["coverings"] = py::make_tuple(py::make_tuple(kActions), "int32");
    d["tick"] = py::make_tuple(py::make_tuple(), "int64");
    return d;
  }
  py::dict action_space(const std::string& agent) const {
    id_of(agent);
    py::dict d;
    d["n"] = kActions;
    d["start"] = 1;
    return d;
  }
  void close() { env_->close(); }
  int builtin(const std::string& agent, const std::string& algo) { return env_->builtin(id_of(agent), parse_algorithm(algo)); }
  py::object result() const {
    if (!env_->over()) return py::none();
    py::dict d = to_python(cli::episode_report(p_.common, p_.s, env_->options().others, 0, env_->result(), env_->grid()));
    return d;
  }
  py::object team_checksums() {
    if (env_->team() == nullptr) return py::none();
    std::vector<std::string> out;
    for (int i = 0; i < env_->team()->size(); ++i)
      out.push_back(env_->is_python(i) ? "" : hex64(table_checksum(env_->team()->learner(i).table())));
    return py::cast(out);
  }

 private:
  py::dict observations(py::dict& infos, py::dict* rewards = nullptr, py::dict* terms = nullptr, py::dict* truncs = nullptr) {
    py::dict obs;
    const Grid& g = env_->grid();
    const int n = p_.s.agents.count;
    for (const auto& q : env_->asked()) {
      const DecisionContext& c = *q.ctx;
      py::dict o = observation_of(c, g, n);
      const std::string nm = name(q.agent);
      obs[py::str(nm)] = o;
      py::dict info;
      info["tick"] = c.tick;
      info["reason"] = c.reason == DecisionReason::Conflict ? "conflict" : "reached";
      infos[py::str(nm)] = info;
      const int count = c.map->count();
      // A step's reward: the cells gained since the agent's last rewarded observation (from
      // an empty map for the first), so that the shaping sums to the final map's cells.
      if (rewards != nullptr) {
        (*rewards)[py::str(nm)] = shaping_ * (count - last_count_[static_cast<std::size_t>(q.agent)]);
        last_count_[static_cast<std::size_t>(q.agent)] = count;
      }
    }
    if (terms != nullptr) {
      const bool over = env_->over();
      for (int i : env_->options().python_agents) {
        const std::string nm = name(i);
        (*terms)[py::str(nm)] = over && env_->result().covered;
        (*truncs)[py::str(nm)] = over && !env_->result().covered;
        if (!over) continue;
        // The thesis' reward at the end, R(T) (4.7), with the shaping of the last cells.
        const int count = env_->brain(i).map().count();
        (*rewards)[py::str(nm)] = env_->result().R + shaping_ * (count - last_count_[static_cast<std::size_t>(i)]);
        py::dict info;
        info["T"] = env_->result().T;
        info["covered"] = env_->result().covered;
        info["map_cells"] = count;
        infos[py::str(nm)] = info;
      }
    }
    return obs;
  }

  PyScenario p_;
  double shaping_;
  std::unique_ptr<py_env::Env> env_;
  std::vector<std::string> possible_;
  std::vector<int> last_count_;
  int resets_ = 0;
};

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "uavcov's in-process engine (docs/python.md)";
  py::register_exception<ScenarioError>(m, "ScenarioError", PyExc_ValueError);
  py::register_exception<QTableFileError>(m, "QTableFileError", PyExc_ValueError);

  py::class_<PyScenario>(m, "Scenario", "A validated scenario: a file (None: the thesis' settings), --set overrides, a seed")
      .def(py::init(&make_scenario), py::arg("path") = std::nullopt, py::arg("overrides") = std::vector<std::string>{},
           py::arg("seed") = std::nullopt)
      .def_property_readonly("path", [](const PyScenario& p) -> py::object {
        return p.common.scenario.empty() ? py::none() : py::object(py::str(p.common.scenario));
      })
      .def_property_readonly("overrides", [](const PyScenario& p) { return p.common.sets; })
      .def_property_readonly("hash", [](const PyScenario& p) { return hex64(scenario_hash(p.s)); })
      .def_property_readonly("seed", [](const PyScenario& p) { return p.s.seed; })
      .def("keys", [](const PyScenario& p) {
        std::vector<std::string> k;
        for (const auto& [key, value] : key_values(p.s)) k.push_back(key);
        return k;
      })
      .def("values", [](const PyScenario& p) {
        py::dict d;
        for (const auto& [key, value] : key_values(p.s)) d[py::str(key)] = value;
        return d;
      }, "every key's value as text (as `uavcov keys` and the contract write it)")
      .def("__getitem__", [](const PyScenario& p, const std::string& key) {
        for (const auto& [k, v] : key_values(p.s))
          if (k == key) return v;
        throw py::key_error("no scenario key '" + key + "' (uavcov keys lists them)");
      })
      .def("with_overrides", [](const PyScenario& p, const std::vector<std::string>& more) {
        std::vector<std::string> all = p.common.sets;
        all.insert(all.end(), more.begin(), more.end());
        return make_scenario(p.common.scenario.empty() ? std::nullopt : std::optional<std::string>(p.common.scenario), all,
                             p.common.seed.empty() ? std::nullopt : std::optional<std::string>(p.common.seed));
      }, py::arg("overrides"), "a new scenario: these --set overrides after this one's")
      .def("__repr__", [](const PyScenario& p) {
        return "uavcov.Scenario(" + (p.common.scenario.empty() ? std::string("<defaults>") : p.common.scenario) + ", " +
               std::to_string(p.common.sets.size()) + " overrides, hash " + hex64(scenario_hash(p.s)) + ")";
      });

  m.def("episode", [](const PyScenario& p, const std::string& algo_name, std::uint64_t init, bool records) {
    const Algorithm algo = algo_of(algo_name);
    EpisodeResult r;
    nlohmann::json j;
    {
      py::gil_scoped_release free;
      Engine engine(p.s, algo);
      EpisodeOptions opt;
      opt.trajectory = opt.coverage_curve = records;
      r = engine.run(initial_positions(p.s, p.s.seed, init), opt);
      j = cli::episode_report(p.common, p.s, algo, init, r, engine.grid());
    }
    py::dict d = to_python(j);
    if (records) add_records(d, r);
    return d;
  }, py::arg("scenario"), py::arg("algo") = "miq", py::arg("init") = 0, py::arg("records") = true,
        "one untrained (or planned) episode from initial condition `init`: `uavcov episode --json`'s dict, with "
        "positions, targets and covered_area as arrays when `records`");

  m.def("eval", [](const PyScenario& p, const std::string& algo_name, int inits, bool trained, int episodes) {
    if (inits < 1) throw ScenarioError("inits = " + std::to_string(inits) + ": at least 1");
    const Algorithm algo = trained ? parse_learning_algorithm(algo_name, "eval(trained=True)") : algo_of(algo_name);
    nlohmann::json j;
    {
      py::gil_scoped_release free;
      if (trained) {
        j = cli::eval_trained_report(p.common, p.s, algo, inits, episodes, {});
      } else {
        Engine engine(p.s, algo);
        j = cli::eval_report(p.common, p.s, algo, evaluate(engine, p.s.seed, inits));
      }
    }
    return to_python(j);
  }, py::arg("scenario"), py::arg("algo") = "miq", py::arg("inits") = 100, py::arg("trained") = false,
        py::arg("episodes") = 0, "`uavcov eval [--trained] --json`'s dict (episodes 0: N_T)");

  m.def("train", [](const PyScenario& p, const std::string& algo_name, std::uint64_t init, int episodes,
                    const std::optional<std::string>& load, const std::optional<std::string>& save) {
    const Algorithm algo = parse_learning_algorithm(algo_name, "train");
    nlohmann::json j;
    std::vector<py::dict> tables;
    std::unique_ptr<Engine> engine;
    std::unique_ptr<Team> team;
    {
      py::gil_scoped_release free;
      engine = std::make_unique<Engine>(p.s, algo);
      const auto starts = initial_positions(p.s, p.s.seed, init);
      const EpisodeResult untrained = engine->run(starts);
      team = std::make_unique<Team>(*engine, algo, p.s.seed);
      if (load) team->load(*load, read_checkpoint(*load, algo, p.s).episodes());
      TrainOptions opt;
      opt.max_episodes = episodes > 0 ? episodes : training_episodes(p.s, algo);
      opt.stop_unchanged = p.s.training.stop_unchanged;
      opt.untrained = &untrained;
      const auto t0 = std::chrono::steady_clock::now();
      const TrainResult r = train(*engine, *team, starts, opt);
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (save) save_checkpoint(*save, *team, p.s, r.history);
      j = cli::train_report(p.common, p.s, algo, init, untrained, r, *team, wall);
      if (save) j["saved"] = *save;
    }
    py::dict d = to_python(j);
    py::list qt;
    for (int i = 0; i < team->size(); ++i) qt.append(table_arrays(team->learner(i).table()));
    d["q_tables"] = qt;
    return d;
  }, py::arg("scenario"), py::arg("algo") = "miq", py::arg("init") = 0, py::arg("episodes") = 0,
        py::arg("load") = std::nullopt, py::arg("save") = std::nullopt,
        "`uavcov train --json`'s dict, with every agent's final Q-table as arrays (q_tables); load / save: a "
        "checkpoint folder as --load / --save");

  m.def("load_qtable", [](const std::string& path, const PyScenario& p, const std::string& algo_name, int agent) {
    const Algorithm algo = parse_learning_algorithm(algo_name, "load_qtable");
    QTableHeader expect;
    expect.algorithm = algo;
    expect.agent = static_cast<std::uint32_t>(agent);
    expect.agents = static_cast<std::uint32_t>(p.s.agents.count);
    expect.scenario_hash = scenario_hash(p.s);
    const Grid g(p.s.area.width, p.s.area.height, p.s.sensing_radius);
    QTableHeader got;
    const QTable t = load_qtable(path, expect, StateKeyBuilder(g, p.s.agents.count).words(), &got);
    py::dict d = table_arrays(t);
    d["header"] = header_dict(got);
    return d;
  }, py::arg("path"), py::arg("scenario"), py::arg("algo"), py::arg("agent"),
        "one agent's table file (agent-<i>.e<E>.qt of a checkpoint), checked as the CLI checks it, as arrays");

  m.def("save_qtable", [](const std::string& path, const PyScenario& p, const std::string& algo_name, int agent,
                          py::array_t<std::uint64_t, py::array::c_style | py::array::forcecast> keys,
                          py::array_t<double, py::array::c_style | py::array::forcecast> q,
                          py::array_t<std::uint16_t, py::array::c_style | py::array::forcecast> allowed, std::uint64_t episodes,
                          std::uint64_t training_ticks, const std::optional<std::vector<std::uint64_t>>& rng,
                          const std::optional<py::array_t<std::uint16_t, py::array::c_style | py::array::forcecast>>& experienced,
                          const std::optional<py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>>& next,
                          const std::optional<py::array_t<std::uint16_t, py::array::c_style | py::array::forcecast>>& next_allowed) {
    const Algorithm algo = parse_learning_algorithm(algo_name, "save_qtable");
    const Grid g(p.s.area.width, p.s.area.height, p.s.sensing_radius);
    const int words = StateKeyBuilder(g, p.s.agents.count).words();
    if (keys.ndim() != 2 || keys.shape(1) != words)
      throw std::invalid_argument("keys: expected shape (entries, " + std::to_string(words) + ")");
    const auto rows = static_cast<std::size_t>(keys.shape(0));
    if (q.ndim() != 2 || static_cast<std::size_t>(q.shape(0)) != rows || q.shape(1) != kActions)
      throw std::invalid_argument("q: expected shape (" + std::to_string(rows) + ", 9)");
    auto vector_shape = [&](const char* what, const py::array& x) {
      if (x.ndim() != 1 || static_cast<std::size_t>(x.shape(0)) != rows)
        throw std::invalid_argument(std::string(what) + ": expected shape (" + std::to_string(rows) + ",)");
    };
    auto matrix_shape = [&](const char* what, const py::array& x) {
      if (x.ndim() != 2 || static_cast<std::size_t>(x.shape(0)) != rows || x.shape(1) != kActions)
        throw std::invalid_argument(std::string(what) + ": expected shape (" + std::to_string(rows) + ", 9)");
    };
    vector_shape("allowed", allowed);
    if (experienced) vector_shape("experienced", *experienced);
    if (next) matrix_shape("next", *next);
    if (next_allowed) matrix_shape("next_allowed", *next_allowed);
    auto action_bits = [&](const char* what, std::size_t r, std::uint16_t bits) {
      if ((bits & 1U) != 0 || (bits >> (kActions + 1)) != 0)
        throw std::invalid_argument(std::string(what) + ": row " + std::to_string(r) + " names no action of 1..9 (bits 1..9)");
      return bits;
    };
    QTable t(words);
    for (std::size_t r = 0; r < rows; ++r) {
      const std::uint64_t* k = keys.data(static_cast<py::ssize_t>(r), 0);
      if (t.find(k) >= 0) throw std::invalid_argument("keys: row " + std::to_string(r) + " repeats an earlier key");
      QRow& row = t.row(t.insert(k));
      for (int a = 0; a < kActions; ++a) {
        const double v = *q.data(static_cast<py::ssize_t>(r), a);
        if (!std::isfinite(v)) throw std::invalid_argument("q: row " + std::to_string(r) + " holds a value that is not finite");
        row.q[a] = v;
      }
      const auto ri = static_cast<py::ssize_t>(r);
      row.allowed = action_bits("allowed", r, *allowed.data(ri));
      if (experienced) row.experienced = action_bits("experienced", r, *experienced->data(ri));
      for (int a = 0; a < kActions; ++a) {
        if (next) {
          const std::int32_t n = *next->data(ri, a);
          if (n != kNoNext && n != kTerminal && (n < 0 || static_cast<std::size_t>(n) >= rows))
            throw std::invalid_argument("next: row " + std::to_string(r) + " names row " + std::to_string(n) +
                                        " (a row of the table, -1 or -2)");
          row.next[a] = n;
        }
        if (next_allowed) row.next_allowed[a] = action_bits("next_allowed", r, *next_allowed->data(ri, a));
      }
    }
    QTableHeader h;
    h.algorithm = algo;
    h.agent = static_cast<std::uint32_t>(agent);
    h.agents = static_cast<std::uint32_t>(p.s.agents.count);
    h.scenario_hash = scenario_hash(p.s);
    h.episodes = episodes;
    if (algo == Algorithm::Miq) {
      // MI-Q's tick count and generator (a learner's as `train` seeds it, unless given).
      h.training_ticks = training_ticks;
      if (rng) {
        if (rng->size() != 4) throw std::invalid_argument("rng: expected 4 words (a header's 'rng')");
        std::copy(rng->begin(), rng->end(), h.rng.begin());
      } else {
        h.rng = Rng(derive_seed(p.s.seed, stream::kAgent, static_cast<std::uint64_t>(agent))).state();
      }
    }
    save_qtable(path, t, h);
    return hex64(table_checksum(t));
  }, py::arg("path"), py::arg("scenario"), py::arg("algo"), py::arg("agent"), py::arg("keys"), py::arg("q"),
        py::arg("allowed"), py::arg("episodes") = 0, py::arg("training_ticks") = 0, py::arg("rng") = std::nullopt,
        py::arg("experienced") = std::nullopt, py::arg("next") = std::nullopt, py::arg("next_allowed") = std::nullopt,
        "writes one agent's table in the project's format (atomically); returns its checksum. MI-Q: training_ticks "
        "and rng (4 words, a header's) are its exploration's state; rng None: a fresh learner's generator");

  py::class_<PyEnv>(m, "ParallelEnv",
                    "a step-wise multi-agent episode, PettingZoo's Parallel API in shape (docs/python.md)")
      .def(py::init<const PyScenario&, const std::optional<std::vector<int>>&, const std::string&, const std::string&, double>(),
           py::arg("scenario"), py::arg("python_agents") = std::nullopt, py::arg("others") = "miq",
           py::arg("mode") = "untrained", py::arg("shaping") = 0.0)
      .def("reset", &PyEnv::reset, py::arg("seed") = std::nullopt, py::arg("options") = std::nullopt,
           "-> (observations, infos); options: init (the initial condition of the seed), starts ([[x, y], ...]), episode")
      .def("step", &PyEnv::step, py::arg("actions"), "-> (observations, rewards, terminations, truncations, infos)")
      .def_property_readonly("agents", &PyEnv::agents, "the agents asked for a decision now")
      .def_property_readonly("possible_agents", &PyEnv::possible_agents)
      .def("observation_space", &PyEnv::observation_space, py::arg("agent"), "{name: (shape, dtype)}")
      .def("action_space", &PyEnv::action_space, py::arg("agent"), "{'n': 9, 'start': 1}: actions 1..9")
      .def("builtin", &PyEnv::builtin, py::arg("agent"), py::arg("algo") = "miq",
           "the action agent's untrained built-in policy (mcq, miq) chooses for the decision asked now")
      .def_property_readonly("result", &PyEnv::result, "the episode's `uavcov episode --json` dict once it is over, else None")
      .def("team_checksums", &PyEnv::team_checksums, "the other agents' learners' table checksums (mode learning or greedy)")
      .def("close", &PyEnv::close, "abandons an episode in flight");

  m.def("agent_main", [](const std::vector<std::string>& argv, py::object policy) {
    if (argv.size() < 2) throw std::invalid_argument("agent_main: argv is the agent role's command line (uavcov agent --id I ...)");
    auto fn = std::make_shared<py::object>(std::move(policy));
    cli::RoleHooks hooks;
    hooks.untrained_policy = [fn](const Scenario& s, const Grid& g, int) -> std::unique_ptr<Policy> {
      return std::make_unique<PyPolicy>(fn, g, s.agents.count);
    };
    std::vector<std::string> args = argv;
    std::vector<char*> cargs;
    for (auto& a : args) cargs.push_back(a.data());
    cargs.push_back(nullptr);
    int status = 0;
    {
      py::gil_scoped_release free;
      status = cli::cli_main(static_cast<int>(args.size()), cargs.data(), hooks);
    }
    return status;
  }, py::arg("argv"), py::arg("policy"),
        "runs the agent role's command line (argv[0] the program, then `agent --id I ...` as launch starts it) with "
        "`policy(observation) -> action` flying its untrained episodes; returns the exit status");

  m.def("build_id", &dds::build_id, "the build that made this module (as results' made.build)");
  pymod::bind_fleet(m);
}
