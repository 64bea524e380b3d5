// uavcov.dds and uavcov.AgentBrain (docs/python.md, "An agent over the bus"): what an agent
// process whose fleet protocol is written in Python needs from the project.
//
// uavcov.dds is the fleet's transport and nothing more: a participant as the process's
// identity (DDS Security's, when on) with the topic table's QoS, and writers and readers of the
// table's topics that carry samples as bytes, the CDR that crosses the wire (raw.h). What the
// bytes mean, who may have sent them, when to join, answer, learn and end is the caller's
// (tools/python/uavcov/cdr.py reads the IDL; tools/python/examples/bus_agent.py is the
// protocol).
//
// uavcov.AgentBrain is the agent's core (agent_core.h): the γ-map, the fusion and the cases
// of a decision, the learner (MC-Q's neighbours asked through the caller's `peers`); a Python
// policy may choose its untrained case-1 decisions.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "module.h"
#include "uavcov/agent_core.h"
#include "uavcov/dds/bus.h"
#include "uavcov/dds/convert.h"
#include "uavcov/dds/raw.h"
#include "uavcov/dds/security.h"
#include "uavcov/dds/topics.h"
#include "uavcov/dds/trust.h"
#include "uavcov/faults.h"
#include "uavcov/learners.h"
#include "uavcov/persist.h"
#include "uavcov/training.h"

namespace uavcov::pymod {
namespace {

namespace fdds = eprosima::fastdds::dds;

py::bytes prefix_bytes(const dds::Prefix& p) { return py::bytes(reinterpret_cast<const char*>(p.data()), p.size()); }

dds::Prefix to_prefix(const py::bytes& b) {
  const std::string s = b;
  if (s.size() != 12) throw std::invalid_argument("a participant's GUID prefix is 12 bytes, not " + std::to_string(s.size()));
  dds::Prefix p{};
  std::copy(s.begin(), s.end(), p.begin());
  return p;
}

struct Endpoint {
  std::shared_ptr<dds::Bus> bus;  // keeps the participant while an endpoint of it lives
  const dds::TopicSpec* spec = nullptr;
  std::string name;
};

class PyWriter : public Endpoint {
 public:
  fdds::DataWriter* w = nullptr;
  void write(const py::bytes& cdr) {
    dds::RawSample s;
    const std::string b = cdr;
    if (b.size() < 4) throw std::invalid_argument(name + ": a sample is its CDR, encapsulation first (4 bytes at least)");
    s.cdr.assign(b.begin(), b.end());
    dds::send(w, s);
  }
  int matched() const { return dds::matched(w); }
};

class PyReader : public Endpoint {
 public:
  fdds::DataReader* r = nullptr;
  // Every sample now available: (cdr, participant, received_ns, sourced_ns).
  py::list take() {
    py::list out;
    dds::RawSample s;
    fdds::SampleInfo info;
    while (r->take_next_sample(&s, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      out.append(py::make_tuple(py::bytes(reinterpret_cast<const char*>(s.cdr.data()), s.cdr.size()),
                                prefix_bytes(dds::prefix_of(info)), dds::ns_of(info.reception_timestamp),
                                dds::ns_of(info.source_timestamp)));
    }
    return out;
  }
  int matched() const { return dds::matched(r); }
};

class PyParticipant {
 public:
  PyParticipant(int domain, const PyScenario& p, const std::string& identity, int participant_id)
      : agents_(p.s.agents.count), bus_(std::make_shared<dds::Bus>(domain, p.s.network, identity, participant_id)) {}

  std::shared_ptr<PyWriter> writer(const std::string& name) {
    return endpoint<PyWriter>(name, [&](PyWriter& w, int index) { w.w = bus_->writer(*w.spec, index, dds::raw_type(*w.spec)); });
  }
  std::shared_ptr<PyReader> reader(const std::string& name) {
    return endpoint<PyReader>(
        name, [&](PyReader& r, int index) { r.r = bus_->reader(*r.spec, index, nullptr, true, dds::raw_type(*r.spec)); });
  }
  // The endpoints this process needs matched before it says it is ready (MatchList).
  void need_writer(const PyWriter& w, int count, const std::string& peer) { needed_.need(w.w, count, peer); }
  void need_reader(const PyReader& r, int count, const std::string& peer) { needed_.need(r.r, count, peer); }
  bool ready() { return bus_->ready(needed_); }
  std::string missing() const { return needed_.missing(); }
  // Fast DDS 2.9.1's start-up races (Bus::check_start): raises HandshakeStuck.
  void check_start(double seconds) const { bus_->check_start(needed_, seconds); }
  bool wait(double seconds) {
    py::gil_scoped_release free;
    return bus_->wait(seconds);
  }
  py::bytes prefix() const { return prefix_bytes(bus_->prefix()); }
  bool gone(const py::bytes& p) const { return bus_->gone(to_prefix(p)); }
  void stop() { bus_->stop(); }

 private:
  // An endpoint of the topic `name` (its raw type), made by `make(endpoint, index)`.
  template <class E, class Make>
  std::shared_ptr<E> endpoint(const std::string& name, Make make) {
    auto e = std::make_shared<E>();
    int index = -1;
    e->spec = find(name, index);
    e->bus = bus_;
    e->name = name;
    make(*e, index);
    return e;
  }
  const dds::TopicSpec* find(const std::string& name, int& index) const {
    const dds::TopicSpec* t = dds::find_topic(name, agents_, &index);
    if (!t || !t->fleet) throw std::invalid_argument("'" + name + "' is not a topic of a fleet of " + std::to_string(agents_) +
                                                     " agents (uavcov topics)");
    return t;
  }
  int agents_;
  std::shared_ptr<dds::Bus> bus_;
  dds::MatchList needed_;
};

EpisodeMode mode_of(const std::string& m) {
  if (m == "untrained") return EpisodeMode::Untrained;
  if (m == "learning") return EpisodeMode::Learning;
  if (m == "greedy") return EpisodeMode::Greedy;
  if (m == "greedy_best") return EpisodeMode::GreedyBest;
  throw std::invalid_argument("mode '" + m + "': untrained, learning, greedy or greedy_best");
}

msg::GammaCell cell_of(const py::handle& d) {
  msg::GammaCell c;
  c.row(d["row"].cast<std::int16_t>());
  c.col(d["col"].cast<std::int16_t>());
  return c;
}

// A DecisionRequest as the IDL's fields (the dict cdr.py decodes).
msg::DecisionRequest request_msg(const py::dict& d) {
  msg::DecisionRequest m;
  const py::handle h = d["header"];
  m.header(dds::stamp(h["run"].cast<std::uint64_t>(), h["episode"].cast<std::uint32_t>(), h["tick"].cast<std::int32_t>(),
                      h["sender"].cast<std::int16_t>()));
  m.agent(d["agent"].cast<std::int16_t>());
  m.round(d["round"].cast<std::int16_t>());
  const auto reason = d["reason"].cast<std::uint32_t>();
  if (reason > static_cast<std::uint32_t>(msg::REASON_KILLED)) throw dds::BadSample("reason " + std::to_string(reason) + " is not a RequestReason");
  m.reason(static_cast<msg::RequestReason>(reason));
  m.x(d["x"].cast<double>());
  m.y(d["y"].cast<double>());
  const auto cov = d["coverings"].cast<std::vector<std::int32_t>>();
  if (cov.size() != m.coverings().size()) throw dds::BadSample("coverings: not 10 values");
  std::copy(cov.begin(), cov.end(), m.coverings().begin());
  m.arrival_coverings(d["arrival_coverings"].cast<std::int32_t>());
  m.alive(d["alive"].cast<std::vector<std::uint64_t>>());
  for (const py::handle n : d["neighbours"].cast<py::list>()) {
    msg::NeighbourInfo v;
    v.id(n["id"].cast<std::int16_t>());
    v.current(cell_of(n["current"]));
    v.next(cell_of(n["next"]));
    v.gamma_map(n["gamma_map"].cast<std::vector<std::uint64_t>>());
    m.neighbours().push_back(std::move(v));
  }
  return m;
}

// MC-Q's (5.2) neighbours for a process of Python's: `ask(neighbours, episode, tick, key,
// action, reward) -> [(experienced, xi)]`, the process's own exchange over the ξ topics.
class PyPeers : public PeersAllAtOnce {
 public:
  PyPeers(py::object ask, int words) : ask_(std::move(ask)), words_(words) {}
  void xi_all(const int* neighbours, int count, XiWhen when, const std::uint64_t* key, int action, double reward,
              std::vector<char>& experienced, std::vector<double>& out) const override {
    py::gil_scoped_acquire gil;
    const py::list r = ask_(std::vector<int>(neighbours, neighbours + count), when.episode, when.tick,
                            std::vector<std::uint64_t>(key, key + words_), action, reward);
    if (static_cast<int>(r.size()) != count)
      throw std::invalid_argument("the peers' ask() answered " + std::to_string(r.size()) + " of " + std::to_string(count) +
                                  " neighbours");
    experienced.assign(static_cast<std::size_t>(count), 0);
    out.assign(static_cast<std::size_t>(count), 0.0);
    for (int k = 0; k < count; ++k) {
      const py::tuple t = r[static_cast<std::size_t>(k)].cast<py::tuple>();
      experienced[static_cast<std::size_t>(k)] = t[0].cast<bool>();
      out[static_cast<std::size_t>(k)] = t[1].cast<double>();
    }
  }

 private:
  py::object ask_;
  int words_;
};

// One agent's core (agent_core.h) for a process of Python's: the same decisions and learning
// as the built-in agent process's (agent_node.cpp).
class PyBrain {
 public:
  PyBrain(const PyScenario& p, int id, const std::string& algo, py::object policy, const std::optional<std::string>& load,
          py::object peers)
      : s_(p.s), id_(id), algo_(parse_algorithm(algo)), grid_(s_.area.width, s_.area.height, s_.sensing_radius),
        schedule_(s_) {
    if (id < 0 || id >= s_.agents.count)
      throw ScenarioError("agent " + std::to_string(id) + " does not exist (agents.count = " + std::to_string(s_.agents.count) + ")");
    if (algo_ == Algorithm::Mcq && peers.is_none())
      throw std::invalid_argument("algo mcq: MC-Q's update (5.2) asks the neighbours: give peers=ask, the exchange over the ξ "
                                  "topics");
    std::unique_ptr<Policy> untrained;
    if (!policy.is_none()) untrained = std::make_unique<PyPolicy>(std::make_shared<py::object>(policy), grid_, s_.agents.count);
    else untrained = make_untrained_policy(algo_, s_.decision.tie_break, grid_, id, &s_.motion);
    std::unique_ptr<Learner> l;
    if (algo_ == Algorithm::Miq) l = std::make_unique<MiqLearner>(s_, grid_, id, s_.seed);
    if (algo_ == Algorithm::Mcq) {
      auto mcq = std::make_unique<McqLearner>(s_, grid_, id);
      peers_ = std::make_unique<PyPeers>(peers, mcq->keys().words());
      mcq->set_peers(peers_.get());
      l = std::move(mcq);
    }
    if (l && load) {
      const CheckpointInfo c = read_checkpoint(*load, algo_, s_);
      const std::string file = agent_table_file(*load, id, c.episodes());
      QTableHeader got;
      QTable t = load_qtable(file, learner_header(*l, algo_, s_, 0), l->keys().words(), &got);
      restore_learner(*l, std::move(t), got);
    } else if (load) {
      throw std::invalid_argument("load: algo " + algo + " does not learn");
    }
    core_ = std::make_unique<AgentCore>(grid_, id, std::move(untrained), std::move(l));
    core_->set_keep_best(s_.training.keep_best);
  }
  void start(int episode, const std::string& mode, const std::vector<double>& starts, const std::vector<int>& alive) {
    const EpisodeMode m = mode_of(mode);
    if (m != EpisodeMode::Untrained && core_->learner() == nullptr)
      throw std::invalid_argument(std::string("a learning or greedy episode, but algo ") + algorithm_name(algo_) + " does not learn");
    if (starts.size() != 2 * static_cast<std::size_t>(s_.agents.count))
      throw std::invalid_argument("starts: 2N = " + std::to_string(2 * s_.agents.count) + " values");
    std::vector<Vec2> p;
    for (std::size_t k = 0; k < starts.size(); k += 2) p.emplace_back(starts[k], starts[k + 1]);
    std::vector<char> a(static_cast<std::size_t>(s_.agents.count), 0);
    for (int i : alive) {
      if (i < 0 || i >= s_.agents.count) throw std::invalid_argument("alive: agent " + std::to_string(i) + " does not exist");
      a[static_cast<std::size_t>(i)] = 1;
    }
    core_->start(episode, m, p, a);
  }
  // The request's fields checked as the built-in agent checks them (a BadSample: ValueError),
  // then the decision and the map after it.
  py::dict decide(const py::dict& request) {
    const msg::DecisionRequest m = request_msg(request);
    const DecisionRequest req = dds::request_of(m, grid_, s_.agents.count, id_, views_, maps_, alive_);
    const Decision d = core_->decide(req);
    msg::GammaDecision out;
    dds::decision_msg(d, core_->map(), m.round(), out);
    py::dict r;
    r["action"] = out.action();
    py::dict t;
    t["row"] = out.target().row();
    t["col"] = out.target().col();
    r["target"] = t;
    r["decision_case"] = static_cast<int>(out.decision_case());
    r["restricted"] = out.restricted();
    r["gamma_map"] = out.gamma_map();
    return r;
  }
  void learn(double R, double T, int ticks, const std::vector<int>& neighbours) { core_->learn(R, T, ticks, neighbours); }
  // The scripted stall of this agent in `episode` (faults.processes): (tick, seconds), or None.
  py::object stall(int episode) const {
    const ProcessSchedule::Stall st = schedule_.stall(id_, episode);
    if (st.tick < 0) return py::none();
    return py::make_tuple(st.tick, st.seconds);
  }
  // Writes the table as of `learned` learning episodes to DIR (the coordinator's checkpoint):
  // this generation and the one before are kept. Returns the file.
  std::string save(const std::string& dir, std::uint64_t learned) {
    if (core_->learner() == nullptr) throw std::invalid_argument("save: this agent does not learn");
    if (learned != core_->learned())
      throw std::invalid_argument("a checkpoint of " + std::to_string(learned) + " learning episodes; this agent's table holds " +
                                  std::to_string(core_->learned()));
    core_->settle();
    const std::string file = agent_table_file(dir, id_, learned);
    save_qtable(file, core_->learner()->table(), learner_header(*core_->learner(), algo_, s_, learned));
    if (saved_.empty() || saved_.back() != learned) saved_.push_back(learned);
    if (saved_.size() > 2) saved_.erase(saved_.begin());
    remove_other_tables(dir, id_, saved_);
    return file;
  }
  // MC-Q: ξ(s, a) from this agent's table as of (episode, tick), for a neighbour's query:
  // (experienced, xi).
  py::tuple xi_at(std::uint32_t episode, std::int32_t tick, const std::vector<std::uint64_t>& key, int action, double reward) {
    McqLearner* m = core_->mcq();
    if (!m) throw std::invalid_argument("xi_at: only an MC-Q agent answers ξ queries");
    if (static_cast<int>(key.size()) != m->keys().words() || action < 1 || action > kActions || !std::isfinite(reward))
      throw dds::BadSample("a ξ query of a key of " + std::to_string(key.size()) + " words, action " + std::to_string(action) +
                           ", or a reward that is not a number");
    double xi = 0;
    const bool e = m->xi_at(XiWhen{episode, tick}, key.data(), action, reward, xi);
    return py::make_tuple(e, xi);
  }
  int key_words() const { return core_->learner() ? core_->learner()->keys().words() : 0; }
  bool learns() const { return core_->learner() != nullptr; }
  std::uint64_t learned() const { return core_->learned(); }
  void set_learned(std::uint64_t n) { core_->set_learned(n); }
  std::size_t entries() const { return core_->entries(); }
  std::uint64_t checksum() const { return core_->checksum(); }

 private:
  Scenario s_;
  int id_;
  Algorithm algo_;
  Grid grid_;
  ProcessSchedule schedule_;
  std::unique_ptr<PyPeers> peers_;  // before core_, whose learner asks it
  std::unique_ptr<AgentCore> core_;
  std::vector<NeighbourView> views_;
  std::vector<CellSet> maps_;
  std::vector<char> alive_;
  std::vector<std::uint64_t> saved_;
};

}  // namespace

void bind_fleet(py::module_& m) {
  py::module_ d = m.def_submodule("dds", "the fleet's bus as raw CDR samples, for agents written in Python (docs/python.md)");
  static py::exception<dds::HandshakeStuck> stuck(d, "HandshakeStuck", PyExc_RuntimeError);
  py::register_exception<dds::BadSample>(d, "BadSample", PyExc_ValueError);
  py::register_exception<dds::DdsError>(d, "DdsError", PyExc_RuntimeError);
  d.attr("PROTOCOL") = dds::kProtocolVersion;
  d.attr("SENDER_WORLD") = dds::kSenderWorld;
  d.attr("SENDER_COORDINATOR") = dds::kSenderCoordinator;

  py::class_<PyWriter, std::shared_ptr<PyWriter>>(d, "Writer", "a writer of one topic: write(cdr) sends one sample")
      .def("write", &PyWriter::write, py::arg("cdr"))
      .def_property_readonly("matched", &PyWriter::matched, "matched remote readers")
      .def_property_readonly("topic", [](const PyWriter& w) { return w.name; })
      .def_property_readonly("type", [](const PyWriter& w) { return std::string(w.spec->type); })
      .def_property_readonly("kind", [](const PyWriter& w) { return std::string(w.spec->kind); });
  py::class_<PyReader, std::shared_ptr<PyReader>>(d, "Reader",
                                                  "a reader of one topic: take() -> [(cdr, participant, received_ns, sourced_ns)]")
      .def("take", &PyReader::take)
      .def_property_readonly("matched", &PyReader::matched, "matched remote writers")
      .def_property_readonly("topic", [](const PyReader& r) { return r.name; })
      .def_property_readonly("type", [](const PyReader& r) { return std::string(r.spec->type); })
      .def_property_readonly("kind", [](const PyReader& r) { return std::string(r.spec->kind); },
                             "what a refused sample of it is called in the counts");
  py::class_<PyParticipant>(d, "Participant",
                            "one DDS participant of a fleet's domain as `identity` (world, coordinator, agent-<i>), with the "
                            "scenario's network settings (transport, discovery, DDS Security)")
      .def(py::init<int, const PyScenario&, const std::string&, int>(), py::arg("domain"), py::arg("scenario"),
           py::arg("identity"), py::arg("participant_id") = -1)
      .def("writer", &PyParticipant::writer, py::arg("topic"), "a writer of the topic (its name, as `uavcov topics` lists it)")
      .def("reader", &PyParticipant::reader, py::arg("topic"),
           "a reader of the topic; its samples wake wait()")
      .def("need", &PyParticipant::need_writer, py::arg("writer"), py::arg("count") = 1, py::arg("peer") = "")
      .def("need", &PyParticipant::need_reader, py::arg("reader"), py::arg("count") = 1, py::arg("peer") = "",
           "an endpoint that must have matched `count` others (of `peer`: world, coordinator, agent-<i>) before ready()")
      .def("ready", &PyParticipant::ready, "every needed endpoint has matched")
      .def_property_readonly("missing", &PyParticipant::missing, "the needed endpoints not matched yet")
      .def("check_start", &PyParticipant::check_start, py::arg("seconds"),
           "raises HandshakeStuck when a start-up cannot complete (a Fast DDS 2.9.1 race): start again with a new participant")
      .def("wait", &PyParticipant::wait, py::arg("seconds"), "until a reader has data or `seconds` pass (the GIL released)")
      .def_property_readonly("prefix", &PyParticipant::prefix, "this participant's GUID prefix (12 bytes)")
      .def("gone", &PyParticipant::gone, py::arg("participant"), "the participant's lease lapsed (its process died)")
      .def("stop", &PyParticipant::stop);
  d.def("contract", [](const PyScenario& p, const std::string& role, const std::string& algo) {
    const dds::Contract c = dds::contract_of(p.s, role, algo);
    py::dict r;
    r["protocol"] = c.protocol;
    r["build"] = c.build;
    r["algo"] = c.algo;
    r["scenario_hash"] = c.scenario_hash;
    r["keys"] = c.keys;
    return r;
  }, py::arg("scenario"), py::arg("role"), py::arg("algo"),
        "the contract a process of `role` announces in its Join (protocol, build, algo, scenario_hash, keys)");
  d.def("participant_id_of", &dds::participant_id_of, py::arg("sender"),
        "the RTPS participant id of a role (-1 world, -2 coordinator, an agent id): its ports");
  d.def("hang_seconds", &dds::hang_seconds, py::arg("agents"), "how long a start-up may stand still before starting again");
  d.def("agent_identity", &dds::security::agent_identity, py::arg("agent"));

  py::class_<PyBrain>(m, "AgentBrain",
                      "one agent's core (common/agent_core.h): its γ-map, the fusion and cases of a decision, its learner; "
                      "`policy(observation) -> action` (None: the built-in one) chooses the untrained case-1 decisions")
      .def(py::init<const PyScenario&, int, const std::string&, py::object, const std::optional<std::string>&, py::object>(),
           py::arg("scenario"), py::arg("agent"), py::arg("algo") = "miq", py::arg("policy") = py::none(),
           py::arg("load") = std::nullopt, py::arg("peers") = py::none())
      .def("start", &PyBrain::start, py::arg("episode"), py::arg("mode"), py::arg("starts"), py::arg("alive"))
      .def("decide", &PyBrain::decide, py::arg("request"),
           "a DecisionRequest's fields -> the GammaDecision's (action, target, decision_case, restricted, gamma_map)")
      .def("learn", &PyBrain::learn, py::arg("R"), py::arg("T"), py::arg("ticks"), py::arg("neighbours"))
      .def("stall", &PyBrain::stall, py::arg("episode"))
      .def("xi_at", &PyBrain::xi_at, py::arg("episode"), py::arg("tick"), py::arg("key"), py::arg("action"), py::arg("reward"),
           "MC-Q: (experienced, ξ) for a neighbour's query, from this table as of (episode, tick)")
      .def_property_readonly("key_words", &PyBrain::key_words, "the 64-bit words of a state key (a ξ query's key)")
      .def("save", &PyBrain::save, py::arg("folder"), py::arg("learned"))
      .def_property_readonly("learns", &PyBrain::learns)
      .def_property("learned", &PyBrain::learned, &PyBrain::set_learned)
      .def_property_readonly("entries", &PyBrain::entries)
      .def_property_readonly("checksum", &PyBrain::checksum);
}

}  // namespace uavcov::pymod
