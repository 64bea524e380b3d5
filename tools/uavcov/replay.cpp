// `uavcov replay FILE --check | --publish` and `uavcov record info FILE` (docs/recording.md).
#include <spdlog/spdlog.h>

#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <deque>
#include <functional>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "record_commands.h"
#include "uavcov/dds/bus.h"
#include "uavcov/dds/convert.h"
#include "uavcov/dds/inbox.h"
#include "uavcov/dds/trust.h"
#include "uavcov/eval.h"
#include "uavcov/faults.h"
#include "uavcov/report.h"
#include "uavcov/training.h"
#include <filesystem>

namespace uavcov::cli {
namespace {
using eprosima::fastrtps::rtps::SerializedPayload_t;


// A recorded raw sample, decoded into its generated type (the topic table's).
struct Decoded {
  const dds::TopicSpec* spec = nullptr;
  int index = -1;
  dds::fdds::TypeSupport type;
  void* data = nullptr;
  Decoded() = default;
  Decoded(const Decoded&) = delete;
  Decoded(Decoded&& o) noexcept : spec(o.spec), index(o.index), type(o.type), data(o.data) { o.data = nullptr; }
  ~Decoded() {
    if (data) type->deleteData(data);
  }
};

// Decodes a raw channel's message; false for a channel that is not a fleet topic.
bool decode(const rec::RecordedMessage& m, int agents, Decoded& out, const std::string& file) {
  if (m.encoding != "cdr") return false;
  int index = -1;
  const dds::TopicSpec* t = dds::find_topic(m.topic, agents, &index);
  if (!t) return false;
  if (m.schema != t->type)
    throw rec::RecordError(file + ": channel " + m.topic + " has schema " + m.schema + ", the topic table's type is " +
                           t->type);
  out.spec = t;
  out.index = index;
  out.type = t->make_type();
  out.data = out.type->createData();
  SerializedPayload_t payload(static_cast<std::uint32_t>(m.data.size()));
  std::memcpy(payload.data, m.data.data(), m.data.size());
  payload.length = static_cast<std::uint32_t>(m.data.size());
  if (!out.type->deserialize(&payload, out.data))
    throw rec::RecordError(file + ": a message on " + m.topic + " (sequence " + std::to_string(m.sequence) +
                           ") does not decode as " + t->type);
  return true;
}

// The fields a check compares, flattened to (name, value): what a run's result depends on.
// Left out: the run id (a fleet's is random), what says how a process fared rather than what
// it computed (refused-sample counts, wall profiles, the members table) and the learning
// counts that a restart's process takes from the coordinator.
struct Fields {
  std::vector<std::pair<std::string, std::string>> v;
  void num(const std::string& k, double x) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", x);
    v.emplace_back(k, b);
  }
  void num(const std::string& k, long long x) { v.emplace_back(k, std::to_string(x)); }
  void u(const std::string& k, unsigned long long x) { v.emplace_back(k, std::to_string(x)); }
  template <typename T>
  void seq(const std::string& k, const std::vector<T>& xs) {
    v.emplace_back(k + ".size", std::to_string(xs.size()));
    for (std::size_t i = 0; i < xs.size(); ++i) {
      if constexpr (std::is_floating_point_v<T>)
        num(k + "[" + std::to_string(i) + "]", static_cast<double>(xs[i]));
      else
        num(k + "[" + std::to_string(i) + "]", static_cast<long long>(xs[i]));
    }
  }
  void cell(const std::string& k, const msg::GammaCell& c) {
    num(k + ".row", static_cast<long long>(c.row()));
    num(k + ".col", static_cast<long long>(c.col()));
  }
  void cells(const std::string& k, const std::vector<msg::GammaCell>& cs) {
    v.emplace_back(k + ".size", std::to_string(cs.size()));
    for (std::size_t i = 0; i < cs.size(); ++i) cell(k + "[" + std::to_string(i) + "]", cs[i]);
  }
};

// Which samples a check compares, and their fields; false for those it leaves out.
bool fields_of(const dds::TopicSpec& t, const void* d, Fields& f, std::uint32_t& episode, long& tick) {
  auto head = [&](const msg::Stamp& h) {
    episode = h.episode();
    tick = h.tick();
    f.num("header.episode", static_cast<long long>(h.episode()));
    f.num("header.tick", static_cast<long long>(h.tick()));
    f.num("header.sender", static_cast<long long>(h.sender()));
  };
  switch (t.id) {
    case dds::TopicId::Control: {
      const auto& m = *static_cast<const msg::EpisodeControl*>(d);
      if (m.command() != msg::CONTROL_START) return false;
      head(m.header());
      f.num("mode", static_cast<long long>(m.mode()));
      f.seq("starts", m.starts());
      f.seq("alive", m.alive());
      return true;
    }
    case dds::TopicId::WorldState: {  // one state of a sample (see states_of)
      const auto& m = *static_cast<const msg::WorldState*>(d);
      head(m.header());
      f.num("time", m.time());
      f.seq("positions", m.positions());
      f.seq("velocities", m.velocities());
      f.cells("current", m.current());
      f.cells("next", m.next());
      f.seq("alive", m.alive());
      f.num("covered_cells", static_cast<long long>(m.covered_cells()));
      f.seq("covered", m.covered());
      f.seq("links", m.links());
      f.num("lost_exchanges", static_cast<long long>(m.lost_exchanges()));
      f.num("delayed_exchanges", static_cast<long long>(m.delayed_exchanges()));
      f.num("lost_positions", static_cast<long long>(m.lost_positions()));
      f.num("delayed_positions", static_cast<long long>(m.delayed_positions()));
      return true;
    }
    case dds::TopicId::Request: {
      const auto& m = *static_cast<const msg::DecisionRequest*>(d);
      head(m.header());
      f.num("agent", static_cast<long long>(m.agent()));
      f.num("round", static_cast<long long>(m.round()));
      f.num("reason", static_cast<long long>(m.reason()));
      if (m.reason() == msg::REASON_KILLED) return true;
      f.num("x", m.x());
      f.num("y", m.y());
      for (int a = 0; a < 10; ++a) f.num("coverings[" + std::to_string(a) + "]", static_cast<long long>(m.coverings()[a]));
      f.num("arrival_coverings", static_cast<long long>(m.arrival_coverings()));
      f.seq("alive", m.alive());
      f.v.emplace_back("neighbours.size", std::to_string(m.neighbours().size()));
      for (std::size_t j = 0; j < m.neighbours().size(); ++j) {
        const auto& n = m.neighbours()[j];
        const std::string k = "neighbours[" + std::to_string(j) + "]";
        f.num(k + ".id", static_cast<long long>(n.id()));
        f.cell(k + ".current", n.current());
        f.cell(k + ".next", n.next());
        f.seq(k + ".gamma_map", n.gamma_map());
      }
      return true;
    }
    case dds::TopicId::Decision: {
      const auto& m = *static_cast<const msg::GammaDecision*>(d);
      head(m.header());
      f.num("round", static_cast<long long>(m.round()));
      f.num("action", static_cast<long long>(m.action()));
      f.cell("target", m.target());
      f.num("decision_case", static_cast<long long>(m.decision_case()));
      f.num("restricted", static_cast<long long>(m.restricted()));
      f.seq("gamma_map", m.gamma_map());
      return true;
    }
    case dds::TopicId::Report: {
      const auto& m = *static_cast<const msg::EpisodeReport*>(d);
      head(m.header());
      f.num("T", m.T());
      f.num("covered", static_cast<long long>(m.covered()));
      f.num("ticks", static_cast<long long>(m.ticks()));
      f.u("trajectory_hash", m.trajectory_hash());
      f.num("min_separation", m.min_separation());
      f.num("min_separation_tick", static_cast<long long>(m.min_separation_tick()));
      f.num("near_miss_ticks", static_cast<long long>(m.near_miss_ticks()));
      f.num("decisions", static_cast<long long>(m.decisions()));
      f.num("conflicts", static_cast<long long>(m.conflicts()));
      f.num("unresolved_conflicts", static_cast<long long>(m.unresolved_conflicts()));
      f.num("diagonal_moves", static_cast<long long>(m.diagonal_moves()));
      f.num("rounds", static_cast<long long>(m.rounds()));
      f.seq("final_neighbours", m.final_neighbours());
      f.seq("visits", m.visits());
      f.seq("lost_agents", m.lost_agents());
      f.num("lost_exchanges", static_cast<long long>(m.lost_exchanges()));
      f.num("delayed_exchanges", static_cast<long long>(m.delayed_exchanges()));
      f.num("lost_positions", static_cast<long long>(m.lost_positions()));
      f.num("delayed_positions", static_cast<long long>(m.delayed_positions()));
      return true;
    }
    case dds::TopicId::Reward: {
      const auto& m = *static_cast<const msg::EpisodicReward*>(d);
      head(m.header());
      f.num("R", m.R());
      f.num("T", m.T());
      f.num("ticks", static_cast<long long>(m.ticks()));
      f.seq("final_neighbours", m.final_neighbours());
      f.seq("learners", m.learners());
      return true;
    }
    case dds::TopicId::Status: {
      const auto& m = *static_cast<const msg::AgentStatus*>(d);
      if (m.kind() != msg::STATUS_LEARNED) return false;
      head(m.header());
      f.u("q_entries", m.q_entries());
      f.u("q_checksum", m.q_checksum());
      return true;
    }
    default:
      return false;
  }
}

struct Expected {
  std::uint32_t episode = 0;
  long tick = -1;
  Fields fields;
};

// The compared items of a sample: the sample itself, or each tick's state of a world-state
// sample (so a divergence names its tick, however the ticks were cut into samples).
void each_expected(const dds::TopicSpec& t, const void* d, const std::function<void(Expected&&)>& on) {
  if (t.id == dds::TopicId::WorldState) {
    for (const msg::WorldState& w : static_cast<const msg::WorldStates*>(d)->states()) {
      Expected e;
      if (fields_of(t, &w, e.fields, e.episode, e.tick)) on(std::move(e));
    }
    return;
  }
  Expected e;
  if (fields_of(t, d, e.fields, e.episode, e.tick)) on(std::move(e));
}

struct Divergence : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace

Scenario recorded_scenario(const Common& c, const rec::RunInfo& info, const std::string& file) {
  Scenario s;
  try {
    if (!c.scenario.empty()) {
      s = load_scenario_file(c.scenario);
    } else {
      s = info.scenario_text.empty() ? Scenario{} : load_scenario_string(info.scenario_text, file + " (its scenario)");
      for (const std::string& kv : info.contract) apply_override(s, kv);
    }
    for (const std::string& kv : c.sets) apply_override(s, kv);
    if (!c.seed.empty()) apply_override(s, "seed=" + c.seed);
  } catch (const std::exception& e) {
    throw ScenarioError(std::string(e.what()));
  }
  return s;
}

rec::RunInfo info_of(const rec::RecordingSummary& sum, const std::string& file) {
  if (!sum.has_metadata) throw rec::RecordError(file + ": no \"uavcov\" metadata record: not a uavcov recording");
  rec::RunInfo info = rec::from_metadata(sum.metadata, file);
  if (info.protocol != dds::kProtocolVersion)
    throw rec::RecordError(file + ": recorded with protocol " + std::to_string(info.protocol) +
                           "; this build reads protocol " + std::to_string(dds::kProtocolVersion) +
                           " (replay it with the build that made it: " + info.build + ")");
  return info;
}

namespace {

int check(const Common& c, const ReplayArgs& a) {
  // The recording's raw samples, per topic, in the order they were received.
  rec::RecordingSummary first = rec::read_recording(a.file, [](const rec::RecordedMessage&) { return false; });
  const rec::RunInfo info = info_of(first, a.file);
  const Scenario s = recorded_scenario(c, info, a.file);
  std::map<std::string, std::deque<Expected>> recorded;
  std::vector<std::pair<std::vector<Vec2>, std::pair<EpisodeMode, std::pair<std::uint32_t, std::vector<char>>>>> starts;
  std::string algo = info.algo;
  bool checkpoint_start = false;
  const rec::RecordingSummary sum = rec::read_recording(a.file, [&](const rec::RecordedMessage& m) {
    Decoded d;
    if (!decode(m, info.agents, d, a.file)) return true;
    if (d.spec->id == dds::TopicId::Join && algo.empty()) {
      const auto& j = *static_cast<const msg::Join*>(d.data);
      if (d.index >= 0 && !std::string(j.algo()).empty()) algo = j.algo();
    }
    if (d.spec->id == dds::TopicId::Control) {
      const auto& ctl = *static_cast<const msg::EpisodeControl*>(d.data);
      if (ctl.command() == msg::CONTROL_START) {
        std::vector<Vec2> st;
        for (std::size_t k = 0; k + 1 < ctl.starts().size(); k += 2) st.emplace_back(ctl.starts()[k], ctl.starts()[k + 1]);
        std::vector<char> alive(static_cast<std::size_t>(info.agents), 0);
        for (std::int16_t i : ctl.alive())
          if (i >= 0 && i < info.agents) alive[static_cast<std::size_t>(i)] = 1;
        if (starts.empty() && ctl.learned() != 0) checkpoint_start = true;
        starts.push_back({st, {dds::mode_of(ctl.mode()), {ctl.header().episode(), alive}}});
      }
    }
    each_expected(*d.spec, d.data, [&](Expected&& e) { recorded[m.topic].push_back(std::move(e)); });
    return true;
  });
  if (starts.empty()) throw rec::RecordError(a.file + ": no episode start recorded: nothing to re-run");
  if (starts.front().second.second.first != 0)
    throw rec::RecordError(a.file + ": the recording starts at episode " + std::to_string(starts.front().second.second.first) +
                           " (the recorder joined a run under way): the episodes before it cannot be re-run");
  if (checkpoint_start)
    throw rec::RecordError(a.file + ": the run started from a checkpoint (--load or --resume): its Q-tables are not in the "
                           "recording, so it cannot be re-run");
  if (algo.empty()) throw rec::RecordError(a.file + ": no algorithm in its metadata or its agents' joins");
  const Algorithm al = parse_algorithm(algo);
  // Each start as the coordinator chose it: initial condition k of the seed. Found in the
  // recorded scenario, and made again from the scenario checked (another seed, another area).
  const Scenario as_recorded = recorded_scenario(Common{}, info, a.file);
  std::vector<std::vector<Vec2>> candidates;
  auto init_of = [&](const std::vector<Vec2>& st) -> long {
    for (long k = 0; k < 4096; ++k) {
      if (static_cast<std::size_t>(k) >= candidates.size())
        candidates.push_back(initial_positions(as_recorded, as_recorded.seed, static_cast<std::uint64_t>(k)));
      if (candidates[static_cast<std::size_t>(k)] == st) return k;
    }
    return -1;
  };
  bool as_given = false;
  const Grid grid(s.area.width, s.area.height, s.sensing_radius);
  Engine engine(s, al);
  std::unique_ptr<Team> team;
  if (learns(al)) team = std::make_unique<Team>(engine, al, s.seed);
  std::map<std::string, std::size_t> compared;
  std::set<std::string> missing_topics;
  long long total = 0;
  std::string divergence;
  auto compare = [&](const dds::TopicSpec& t, int index, Expected&& e) {
    if (!divergence.empty()) return;
    const std::string name = t.name(index);
    auto it = recorded.find(name);
    if (it == recorded.end() && compared[name] == 0) {
      missing_topics.insert(name);
      return;
    }
    if (it == recorded.end() || it->second.empty()) {
      divergence = "topic " + name + ", episode " + std::to_string(e.episode) + ", tick " + std::to_string(e.tick) +
                   ": the in-process run has a sample more than the recording";
      return;
    }
    const Expected& r = it->second.front();
    const std::size_t n = std::max(r.fields.v.size(), e.fields.v.size());
    for (std::size_t k = 0; k < n; ++k) {
      const auto rf = k < r.fields.v.size() ? r.fields.v[k] : std::make_pair(std::string("(none)"), std::string("(none)"));
      const auto ef = k < e.fields.v.size() ? e.fields.v[k] : std::make_pair(std::string("(none)"), std::string("(none)"));
      if (rf != ef) {
        divergence = "topic " + name + ", episode " + std::to_string(r.episode) + ", tick " + std::to_string(r.tick) +
                     ", field " + (rf.first == ef.first ? rf.first : rf.first + " / " + ef.first) + ": recorded " +
                     rf.second + ", in-process " + ef.second;
        return;
      }
    }
    it->second.pop_front();
    ++compared[name];
    ++total;
  };
  rec::InProcessSamples samples(s, grid, engine, [&](const dds::TopicSpec& t, int index, const void* data, std::uint64_t) {
    each_expected(t, data, [&](Expected&& e) { compare(t, index, std::move(e)); });
  });
  engine.set_observer(&samples);
  const ProcessSchedule schedule(s);
  struct Flown {
    std::uint32_t episode;
    EpisodeMode mode;
    EpisodeResult r;
  };
  std::vector<Flown> flown;
  for (const auto& [st, rest] : starts) {
    if (!divergence.empty()) break;
    const auto& [mode, ep_alive] = rest;
    const auto& [episode, alive] = ep_alive;
    if (static_cast<int>(st.size()) != s.agents.count) {
      divergence = "episode " + std::to_string(episode) + ": the recording starts " + std::to_string(st.size()) +
                   " agents, the scenario has " + std::to_string(s.agents.count);
      break;
    }
    if (mode != EpisodeMode::Untrained && !team) {
      divergence = "episode " + std::to_string(episode) + ": a learning or greedy episode, but " + algo + " does not learn";
      break;
    }
    if (team && !s.faults.processes.empty())
      for (int i = 0; i < s.agents.count; ++i)
        if (schedule.restarts_at(i, static_cast<int>(episode))) team->restart(i);
    EpisodeOptions opt;
    opt.episode = static_cast<int>(episode);
    opt.mode = mode;
    opt.alive = alive;
    const long k = init_of(st);
    as_given = as_given || k < 0;
    // --out: the episodes a fleet's world writes files of (untrained, greedy), recorded as
    // they are flown again; the records change no sample (the comparison goes on).
    const bool files = !a.out.empty() && mode != EpisodeMode::Learning;
    opt.trajectory = opt.coverage_curve = opt.network = files;
    EpisodeResult r = engine.run(k < 0 ? st : initial_positions(s, s.seed, static_cast<std::uint64_t>(k)), opt);
    if (files) flown.push_back({episode, mode, std::move(r)});
  }
  engine.set_observer(nullptr);
  if (divergence.empty())
    for (const auto& [name, q] : recorded)
      if (!q.empty() && compared.count(name) + 1 > 0) {
        divergence = "topic " + name + ", episode " + std::to_string(q.front().episode) + ", tick " +
                     std::to_string(q.front().tick) + ": the recording has " + std::to_string(q.size()) +
                     " sample(s) more than the in-process run";
        break;
      }
  nlohmann::json j = {{"file", a.file}, {"identical", divergence.empty()}, {"compared", total},
                      {"episodes", starts.size()}, {"truncated", sum.truncated}};
  if (!divergence.empty()) j["divergence"] = divergence;
  std::string missing;
  for (const std::string& m : missing_topics) missing += (missing.empty() ? "" : ", ") + m;
  if (!missing.empty()) j["not_recorded"] = missing;
  if (c.json) {
    std::cout << j.dump() << std::endl;
  } else if (divergence.empty()) {
    std::printf("identical: %lld samples of %zu episodes compared with the in-process run%s%s%s\n", total, starts.size(),
                missing.empty() ? "" : "; not in the recording: ", missing.c_str(),
                as_given ? "; some starts are no initial condition of the seed: flown as recorded" : "");
  } else {
    std::printf("divergence: %s (after %lld identical samples)\n", divergence.c_str(), total);
  }
  if (sum.truncated)
    std::fprintf(stderr, "uavcov replay: the recording is truncated (%s): checked up to its last complete chunk\n",
                 sum.truncation.c_str());
  // Episode files only of a replay that is the recording, sample for sample: files of a
  // diverging one would pass for the recorded run's.
  if (!a.out.empty() && divergence.empty()) {
    for (Flown& f : flown) {
      const std::string dir = a.out + "/episodes/episode-" + std::to_string(f.episode);
      std::filesystem::create_directories(dir);
      nlohmann::json ej = episode_json(f.r, grid);
      ej["mode"] = mode_name(f.mode);
      ej["source"] = "replay --check of " + a.file + " (identical to the recording)";
      ej["scenario"] = scenario_json(s, "");
      write_episode_files(dir, f.r, s, ej);
    }
    if (!c.json) std::printf("replay: the files of %zu episodes in %s/episodes\n", flown.size(), a.out.c_str());
  } else if (!a.out.empty()) {
    std::fprintf(stderr, "uavcov replay: no episode files written to %s: the replay diverged from the recording\n",
                 a.out.c_str());
  }
  return divergence.empty() ? proc::kExitOk : proc::kExitFailed;
}

int publish(const Common& c, const ReplayArgs& a) {
  rec::RecordingSummary first = rec::read_recording(a.file, [](const rec::RecordedMessage&) { return false; });
  const rec::RunInfo info = info_of(first, a.file);
  Scenario s = recorded_scenario(c, info, a.file);
  if (a.domain < 0) throw std::invalid_argument("replay --publish: give --domain D");
  if (!(a.rate > 0)) throw std::invalid_argument("replay --rate: must be more than 0");
  if (s.network.security_enabled)
    throw std::invalid_argument("replay --publish writes the fleet's topics as no role of a fleet: give --insecure, on a "
                                "domain of viewers and tools (docs/recording.md)");
  dds::Bus bus(a.domain, s.network, "replay");
  // Every topic's writer first, each matched by a reader, before the first sample: the
  // topics are VOLATILE, so a sample written before a reader matched never reaches it.
  std::map<std::string, dds::fdds::DataWriter*> writers;
  std::set<std::string> observed;  // the topics an observer reads (the rest it gets relayed)
  rec::read_recording(a.file, [&](const rec::RecordedMessage& m) {
    int index = -1;
    if (m.encoding != "cdr" || writers.count(m.topic)) return true;
    if (const dds::TopicSpec* t = dds::find_topic(m.topic, info.agents, &index)) {
      writers[m.topic] = bus.writer(*t, index);
      if (t->reads(dds::Party::Observer, -1, index)) observed.insert(m.topic);
    }
    return true;
  });
  spdlog::info("replay: waiting for a reader of each of {} topics on domain {}", observed.size(), a.domain);
  dds::WaitWatch matched(s.network.discovery_timeout);
  for (;;) {
    std::size_t missing = 0;
    for (const auto& [name, w] : writers) missing += observed.count(name) && dds::matched(w) < 1;
    if (missing == 0) break;
    bus.check_stop();
    if (matched.expired()) {
      spdlog::warn("replay: {} of {} topics have no reader after network.discovery_timeout = {} s: publishing anyway",
                   missing, observed.size(), s.network.discovery_timeout);
      break;
    }
    bus.wait(0.05);
  }
  // The readers' side of the match: a VOLATILE reader that matches a writer after the
  // writer's first samples never gets them (Fast DDS starts it at the writer's next sample),
  // and only the writer's side is visible here. 200 ms was too short once on a busy CI host
  // (a recorder got the last control sample and nothing before it); a second is plenty.
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const auto t0 = std::chrono::steady_clock::now();
  std::uint64_t first_ns = 0;
  long long sent = 0;
  // As the world relayed them: the requests and answers since the last world state go out
  // inside the next one too (uavcov.idl's RelayedSample).
  std::vector<msg::RelayedSample> relayed;
  rec::read_recording(a.file, [&](const rec::RecordedMessage& m) {
    bus.check_stop();
    Decoded d;
    if (!decode(m, info.agents, d, a.file)) return true;
    auto it = writers.find(m.topic);
    if (it == writers.end()) return true;
    if (const std::uint8_t code = dds::relayed_code(d.spec->id)) {
      msg::RelayedSample r;
      r.topic(code);
      r.agent(static_cast<std::int16_t>(d.index));
      r.log_ns(m.log_ns);
      r.publish_ns(m.publish_ns);
      r.cdr(m.data);
      relayed.push_back(std::move(r));
    } else if (d.spec->id == dds::TopicId::WorldState) {
      static_cast<msg::WorldStates*>(d.data)->relayed(std::move(relayed));
      relayed.clear();
    }
    if (first_ns == 0) first_ns = m.log_ns;
    const double at = m.log_ns > first_ns ? (m.log_ns - first_ns) * 1e-9 / a.rate : 0.0;
    const auto due = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(at));
    std::this_thread::sleep_until(due);
    if (!it->second->write(d.data)) throw dds::DdsError("Fast DDS refused to write a sample on " + m.topic);
    ++sent;
    return true;
  });
  // The last samples are still on their way when the loop ends: a writer deleted before its
  // readers acknowledged them drops them (the re-recording then missed the run's last control
  // sample and never ended). Wait for each reader's acknowledgement, as long as discovery.
  std::string unacked;
  const eprosima::fastrtps::Duration_t ack(static_cast<long double>(std::max(1.0, s.network.discovery_timeout)));
  for (const auto& [name, w] : writers)
    if (w->wait_for_acknowledgments(ack) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      unacked += (unacked.empty() ? "" : ", ") + name;
  if (!unacked.empty())
    spdlog::warn("replay: no acknowledgement within {} s from a reader of {}: its last samples may not have arrived",
                 std::max(1.0, s.network.discovery_timeout), unacked);
  std::printf("replay: published %lld samples of %s on domain %d at %g x\n", sent, a.file.c_str(), a.domain, a.rate);
  return proc::kExitOk;
}

}  // namespace

int run_replay(const Common& c, const ReplayArgs& a) {
  if (a.check == a.publish) throw std::invalid_argument("replay: give --check or --publish");
  if (!a.out.empty() && !a.check) throw std::invalid_argument("replay --out: only with --check (the files of a checked replay)");
  return a.check ? check(c, a) : publish(c, a);
}

int run_record_info(const std::string& file, bool json) {
  std::map<std::string, long long> counts;
  std::map<std::string, std::string> schemas;
  std::uint64_t first = 0, last = 0;
  std::vector<double> Ts;
  long long lost_exchanges = 0, delayed_exchanges = 0, lost_positions = 0, delayed_positions = 0, losses = 0,
            restarts = 0, kills = 0;
  rec::RecordingSummary first_pass = rec::read_recording(file, [](const rec::RecordedMessage&) { return false; });
  const rec::RunInfo info = info_of(first_pass, file);
  std::map<int, std::string> joined;
  const rec::RecordingSummary sum = rec::read_recording(file, [&](const rec::RecordedMessage& m) {
    ++counts[m.topic];
    schemas[m.topic] = m.schema;
    if (first == 0 || m.log_ns < first) first = m.log_ns;
    last = std::max(last, m.log_ns);
    Decoded d;
    if (!decode(m, info.agents, d, file)) return true;
    if (d.spec->id == dds::TopicId::Report) {
      const auto& r = *static_cast<const msg::EpisodeReport*>(d.data);
      Ts.push_back(r.T());
      lost_exchanges += r.lost_exchanges();
      delayed_exchanges += r.delayed_exchanges();
      lost_positions += r.lost_positions();
      delayed_positions += r.delayed_positions();
      losses += static_cast<long long>(r.lost_agents().size() / 3);
    } else if (d.spec->id == dds::TopicId::Request) {
      kills += static_cast<const msg::DecisionRequest*>(d.data)->reason() == msg::REASON_KILLED;
    } else if (d.spec->id == dds::TopicId::Join && d.index >= 0) {
      const auto& j = *static_cast<const msg::Join*>(d.data);
      const std::string who = std::to_string(j.pid()) + "@" + std::string(j.host());
      auto it = joined.find(d.index);
      if (it == joined.end())
        joined.emplace(d.index, who);
      else if (it->second != who) {
        ++restarts;
        it->second = who;
      }
    }
    return true;
  });
  nlohmann::json topics = nlohmann::json::array();
  for (const auto& [t, n] : counts) topics.push_back({{"topic", t}, {"schema", schemas[t]}, {"messages", n}});
  double mean = 0;
  for (double T : Ts) mean += T / static_cast<double>(Ts.size());
  nlohmann::json j = {{"file", file},
                      {"source", info.source},
                      {"algo", info.algo},
                      {"agents", info.agents},
                      {"seed", info.seed},
                      {"build", info.build},
                      {"protocol", info.protocol},
                      {"command", info.command},
                      {"topics", topics},
                      {"duration_s", last > first ? (last - first) * 1e-9 : 0.0},
                      {"episodes", Ts.size()},
                      {"T", Ts},
                      {"faults",
                       {{"lost_exchanges", lost_exchanges},
                        {"delayed_exchanges", delayed_exchanges},
                        {"lost_positions", lost_positions},
                        {"delayed_positions", delayed_positions},
                        {"scripted_kills", kills}}},
                      {"lost_agents", losses},
                      {"restarts", restarts},
                      {"chunks", sum.chunks},
                      {"lost_samples", sum.lost_samples},
                      {"truncated", sum.truncated}};
  if (sum.truncated) j["truncation"] = sum.truncation;
  if (json) {
    std::cout << j.dump() << std::endl;
    return 0;
  }
  std::printf("%s: a %s recording (%s, %d agents, seed %" PRIu64 ", protocol %u)\n", file.c_str(), info.source.c_str(),
              info.algo.empty() ? "algorithm unknown" : info.algo.c_str(), info.agents, info.seed, info.protocol);
  std::printf("  build %s\n  made by: %s\n", info.build.c_str(), info.command.c_str());
  std::printf("  %zu episodes over %.2f s%s", Ts.size(), last > first ? (last - first) * 1e-9 : 0.0,
              Ts.empty() ? "\n" : "");
  if (!Ts.empty()) std::printf(", T mean %.2f s (first %.2f, last %.2f)\n", mean, Ts.front(), Ts.back());
  std::printf("  faults: %lld exchanges lost, %lld delayed; %lld positions lost, %lld delayed; %lld scripted kills, %lld UAVs "
              "lost, %lld restarts\n",
              lost_exchanges, delayed_exchanges, lost_positions, delayed_positions, kills, losses, restarts);
  std::printf("  %zu channels in %llu chunks:\n", counts.size(), static_cast<unsigned long long>(sum.chunks));
  for (const auto& [t, n] : counts) std::printf("    %-34s %8lld  %s\n", t.c_str(), n, schemas[t].c_str());
  if (sum.lost_samples > 0)
    std::printf("  INCOMPLETE: %llu samples of the run never reached the recorder\n",
                static_cast<unsigned long long>(sum.lost_samples));
  if (sum.truncated)
    std::printf("  TRUNCATED: %s; read up to byte %llu (its last complete chunk)\n", sum.truncation.c_str(),
                static_cast<unsigned long long>(sum.complete_bytes));
  return 0;
}

}  // namespace uavcov::cli
