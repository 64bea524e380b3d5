// `import uavcov` (docs/python.md): the in-process engine of common/ for Python, through
// Debian's pybind11. Results are the CLI's own JSON (the same functions make it, commands.h)
// as dicts, with NumPy arrays for what is per tick; Q-tables in the project's file format
// (persist.h) as NumPy arrays. Runs release the GIL. No DDS here: a fleet is `uavcov launch`.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.h"
#include "uavcov/dds/trust.h"
#include "uavcov/eval.h"
#include "uavcov/persist.h"
#include "uavcov/report.h"
#include "uavcov/rng.h"
#include "uavcov/training.h"

namespace py = pybind11;
using namespace uavcov;

namespace {

// A scenario as loaded: the file, the overrides in order (as --set takes them), the seed
// override, and the validated result.
struct PyScenario {
  cli::Common common;
  Scenario s;
};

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

  m.def("build_id", &dds::build_id, "the build that made this module (as results' made.build)");
}
