// `uavcov bench --dds`: the synchronisation cost of the distributed runtime, in one run:
// a bare Fast DDS ping-pong between two processes with the project's QoS and transport,
// then fleets of N = 3, 10, 30 and 100 agents (--agents) on this host, as wall time per simulated tick and
// decision rounds per episode, their ratios to the bare round trip, and discovery time; for
// each fleet its bare fleet (the same messages with nothing else); and --turns runs of each
// fleet of up to 30 agents in turn, a round trip before each, whose medians the goals are judged on.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <random>
#include <cstdio>
#include <iostream>
#include <map>
#include <thread>
#include <tuple>

#include <spdlog/spdlog.h>

#include "commands.h"
#include "uavcov/dds/convert.h"
#include "uavcov/dds/process.h"
#include "uavcov/dds/security.h"
#include "uavcov/agent_core.h"
#include "uavcov/eval.h"
#include "uavcov/report.h"
#include "uavcov/world.h"

namespace uavcov::cli {
namespace {
using Clock = std::chrono::steady_clock;
using dds::TopicId;
using dds::topic;


struct RoundTrip {
  double p50_us = 0, p90_us = 0, mean_us = 0;
  double write_p50_us = 0;  // the synchronous write() alone, the sender's share of one way
  double host_cpu_us = -1;  // the host's busy CPU time per round trip, both processes and the kernel
  int samples = 0;
};

// The round trip against `pong`, a dds-pong process already started.
RoundTrip ping_pong(const Scenario& s, int domain, int count, Child& pong) {
  RoundTrip rt;
  {
    dds::Bus bus(domain, s.network, "bench-ping");
    auto* w = bus.writer(topic(TopicId::BenchPing));
    auto* r = bus.reader(topic(TopicId::BenchPong));
    const auto until = Clock::now() + std::chrono::seconds(20);
    while ((dds::matched(w) < 1 || dds::matched(r) < 1) && Clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let the other side match too
    std::vector<double> us, writes;
    msg::AgentStatus m;
    double cpu0 = -1;
    for (int k = 0; k < count + 100; ++k) {
      if (k == 100) cpu0 = proc::host_busy_seconds();
      m.header(dds::stamp(1, 0, k, 0));
      const auto t0 = Clock::now();
      w->write(&m);
      if (k >= 100) writes.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
      bool got = false;
      while (!got) {
        if (!bus.wait(2.0)) throw dds::DdsError("bench ping: no answer from the pong process");
        bus.check_stop();  // a stop makes every wait return at once: never a busy loop
        dds::drain<msg::AgentStatus>(r, [&](const msg::AgentStatus& a) { got = got || a.header().tick() == k; });
      }
      if (k >= 100) us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    }
    msg::AgentStatus stop;
    stop.header(dds::stamp(1, 0, -1, 0));
    w->write(&stop);
    w->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(1, 0));
    const double cpu1 = proc::host_busy_seconds();
    if (cpu0 >= 0 && cpu1 >= cpu0) rt.host_cpu_us = (cpu1 - cpu0) * 1e6 / count;
    std::sort(writes.begin(), writes.end());
    rt.write_p50_us = writes[writes.size() / 2];
    std::sort(us.begin(), us.end());
    rt.samples = static_cast<int>(us.size());
    rt.p50_us = us[us.size() / 2];
    rt.p90_us = us[us.size() * 9 / 10];
    for (double x : us) rt.mean_us += x / static_cast<double>(us.size());
  }
  ::waitpid(pong.pid, &pong.status, 0);  // it ends on the stop sample
  pong.exited = true;
  return rt;
}

RoundTrip ping(const Scenario& s, int domain, int count) {
  std::vector<std::string> a = {self_exe(), "dds-pong", "--domain", std::to_string(domain)};
  if (s.network.transport == Transport::Udp) a.insert(a.end(), {"--set", "network.transport=udp"});
  if (s.network.security_enabled)
    a.insert(a.end(), {"--set", "security.enabled=true", "--set", "security.dir=" + s.network.security});
  else
    a.insert(a.end(), {"--set", "security.enabled=false"});
  std::vector<Child> pong = {spawn("bench pong", a, false, "")};
  try {
    return ping_pong(s, domain, count, pong.front());
  } catch (...) {  // a failure or a stop: the pong stops too, not left to its own 60 s
    stop_all(pong);
    throw;
  }
}

struct FleetFigure {
  int agents = 0;
  double area = 0;
  int episodes = 0;
  double wall_s = 0;
  long ticks = 0;
  long rounds = 0;
  double discovery_s = 0;  // the coordinator's start until every process joined
  double startup_s = 0;  // launch's start to the run's (launch's startup_s)
  std::vector<std::string> hashes;  // each episode's trajectory hash
  nlohmann::json profile;       // the world's wall profile (coordinator JSON "wall_profile")
  nlohmann::json profile_warm;  // the same without the run's first episode ("wall_profile_warm")
  nlohmann::json recording;  // launch --record: the recorder's summary
  nlohmann::json view;       // launch --view: what the viewer saw
};

// Runs `cmd` (a uavcov command with --json) and parses what it prints; `what` names it in the error.
nlohmann::json json_of(const std::string& cmd, const std::string& what) {
  FILE* f = popen(cmd.c_str(), "r");
  if (!f) throw std::runtime_error("bench --dds: cannot start " + what);
  std::string out;
  char buf[65536];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, f)) > 0) out.append(buf, n);
  if (pclose(f) != 0) throw std::runtime_error("bench --dds: " + what + " failed");
  return nlohmann::json::parse(out);
}

FleetFigure fleet(const Common& c, int agents, double side, int episodes, const std::vector<std::string>& extra = {},
                  const std::string& record = "", bool view = false) {
  const std::string exe = self_exe();
  std::string cmd = "timeout 600 " + exe + " launch --json --episodes " + std::to_string(episodes);
  if (!record.empty()) cmd += " --record " + record;
  if (view) cmd += " --view 0";
  if (!c.scenario.empty()) cmd += " --scenario " + c.scenario;
  for (const auto& s : c.sets) cmd += " --set '" + s + "'";
  cmd += " --set agents.count=" + std::to_string(agents) + " --set area.width=" + std::to_string(side) +
         " --set area.height=" + std::to_string(side);
  for (const auto& e : extra) cmd += " --set '" + e + "'";
  const auto j = json_of(cmd, "the N = " + std::to_string(agents) + " fleet");
  FleetFigure fig;
  fig.agents = agents;
  fig.area = side;
  fig.episodes = episodes;
  fig.wall_s = j["run_wall_s"].get<double>();
  if (j.contains("recording")) fig.recording = j["recording"];
  if (j.contains("view")) fig.view = j["view"];
  if (j.contains("discovery_s")) fig.discovery_s = j["discovery_s"].get<double>();
  if (j.contains("startup_s")) fig.startup_s = j["startup_s"].get<double>();
  if (j.contains("wall_profile")) fig.profile = j["wall_profile"];
  if (j.contains("wall_profile_warm")) fig.profile_warm = j["wall_profile_warm"];
  if (j.contains("runs")) {
    for (const auto& r : j["runs"]) {
      fig.ticks += r["ticks"].get<long>();
      fig.rounds += r["rounds"].get<long>();
      fig.hashes.push_back(r["trajectory_hash"].get<std::string>());
    }
  } else {
    fig.ticks = j["ticks"].get<long>();
    fig.rounds = j["rounds"].get<long>();
    fig.hashes.push_back(j["trajectory_hash"].get<std::string>());
  }
  return fig;
}

// One pong of the bare fleet: answers on its own topics, on Fast DDS's listener thread, as
// an agent answers its requests: a DecisionRequest with a GammaDecision of a `words`-word
// map, and nothing decided.
int bare_pong(const Scenario& s, int domain, int id, int words) {
  dds::Bus bus(domain, s.network, "bench-pong-" + std::to_string(id), dds::participant_id_of(id));
  dds::fdds::DataWriter* w =
      bus.writer(topic(TopicId::BareAnswer), id);
  struct Echo : dds::fdds::DataReaderListener {
    dds::fdds::DataWriter* w = nullptr;
    dds::Bus* bus = nullptr;
    msg::GammaDecision out;
    std::atomic<bool> done{false};
    void on_data_available(dds::fdds::DataReader* r) override {
      dds::drain<msg::DecisionRequest>(r, [&](const msg::DecisionRequest& m) {
        if (m.header().tick() < 0) {
          done = true;
          bus->wake();
          return;
        }
        out.header(m.header());
        out.round(m.round());
        w->write(&out);
      });
    }
  } echo;
  echo.w = w;
  echo.bus = &bus;
  echo.out.action(1);
  echo.out.gamma_map().assign(static_cast<std::size_t>(words), 0x5555555555555555ULL);
  dds::fdds::DataReader* r =
      bus.reader(topic(TopicId::BareRequest), id, &echo);
  const auto until = Clock::now() + std::chrono::seconds(120);
  while (!echo.done && !bus.stopped() && Clock::now() < until) bus.wait(0.5);
  r->set_listener(nullptr);  // before the echo goes
  return 0;
}

// The fleet's message pattern with nothing else: n pong processes that answer on the
// listener thread, and this process asking `per_round` of them on average per round (as many
// requests as the fleet's world wrote, to agents drawn at random), waiting for all the
// answers, then the next round. The messages are the fleet's: DecisionRequests with
// `neighbours` neighbours' maps of `words` words on average, GammaDecisions of such a map.
// The same QoS and transport as the fleet, its heartbeat period too
// (network.heartbeat_period, resolved by the bench). It runs in a process of its own (uavcov
// dds-pong --bare-fleet): a participant that was a discovery server's client leaves later
// participants of its process unable to match.

struct BareFleet {
  double us_per_round = 0, host_cpu_us_per_round = -1;
  int rounds = 0;
  double neighbours = 0;  // per request
  int words = 1;          // per γ-map
};

BareFleet bare_fleet(const Scenario& s, int domain, int n, double per_round, int rounds, double neighbours, int words) {
  NetworkConfig net = s.network;
  const double heartbeat = net.heartbeat_period;
  // A discovery server where launch would start one: the fleet's discovery traffic too.
  std::shared_ptr<void> server;
  if (n > kMaxAgentsSimpleDiscovery && net.discovery_server.empty()) {
    server = start_local_discovery_server("the bare fleet of " + std::to_string(n), net.discovery_server);
    spdlog::info("the bare fleet of {}: a discovery server of this run's own on {}", n, net.discovery_server);
  }
  dds::Bus bus(domain, net, "bench-ping", dds::participant_id_of(dds::kSenderWorld));
  std::vector<dds::fdds::DataWriter*> w;
  std::vector<dds::fdds::DataReader*> r;
  for (int i = 0; i < n; ++i) {
    w.push_back(bus.writer(topic(TopicId::BareRequest), i));
    r.push_back(bus.reader(topic(TopicId::BareAnswer), i));
  }
  std::vector<Child> pongs;
  const std::string exe = self_exe(), d = std::to_string(domain);
  // As launch starts agents: above kMaxAgentsAtOnce, with its own server, kAgentWave at a
  // time, kAgentWaveGap apart; and waits that much longer for them to match.
  const bool waves = server && n > kMaxAgentsAtOnce;
  const double wave_pauses = waves ? std::ceil(static_cast<double>(n) / kAgentWave) * kAgentWaveGap : 0;
  for (int i = 0; i < n; ++i) {
    if (waves && i % kAgentWave == 0) std::this_thread::sleep_for(std::chrono::duration<double>(kAgentWaveGap));
    std::vector<std::string> a = {exe, "dds-pong", "--domain", d, "--id", std::to_string(i), "--words", std::to_string(words),
                                  "--set", "network.heartbeat_period=" + std::to_string(heartbeat)};
    if (!net.discovery_server.empty()) a.insert(a.end(), {"--set", "network.discovery_server=" + net.discovery_server});
    if (s.network.transport == Transport::Udp) a.insert(a.end(), {"--set", "network.transport=udp"});
    pongs.push_back(spawn("bench pong " + std::to_string(i), a, false, ""));
  }
  BareFleet b;
  auto stop = [&](bool failed) {
    msg::DecisionRequest m;
    m.header(dds::stamp(1, 0, -1, 0));
    for (auto* x : w) x->write(&m);
    for (auto* x : w) x->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(1, 0));
    if (failed) {  // one that never matched did not hear the stop
      stop_all(pongs);
      return;
    }
    for (Child& p : pongs) {
      ::waitpid(p.pid, &p.status, 0);
      p.exited = true;
    }
  };
  try {
    const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(30 + wave_pauses));
    auto all_matched = [&] {
      for (int i = 0; i < n; ++i)
        if (dds::matched(w[static_cast<std::size_t>(i)]) < 1 || dds::matched(r[static_cast<std::size_t>(i)]) < 1) return false;
      return true;
    };
    while (!all_matched()) {
      if (Clock::now() > until) throw dds::DdsError("bench bare fleet: " + std::to_string(n) + " pongs did not all match");
      bus.check_stop();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let the other sides match too
    std::mt19937 rng(1);
    std::vector<int> order(static_cast<std::size_t>(n));
    std::vector<char> got(static_cast<std::size_t>(n));
    const int whole = static_cast<int>(per_round);
    std::bernoulli_distribution one_more(per_round - whole);
    // The requests: the fleet's shape (position, coverings, alive bits), with `few` or `few` + 1
    // neighbours' maps of `words` words.
    const int few = static_cast<int>(std::floor(neighbours));
    auto request = [&](int count) {
      msg::DecisionRequest m;
      m.reason(msg::REASON_REACHED);
      m.x(12.5);
      m.y(37.5);
      m.alive().assign(static_cast<std::size_t>((n + 63) / 64), ~0ULL);
      m.neighbours().resize(static_cast<std::size_t>(count));
      for (int j = 0; j < count; ++j) {
        auto& x = m.neighbours()[static_cast<std::size_t>(j)];
        x.id(static_cast<std::int16_t>(j));
        x.current().row(1);
        x.current().col(2);
        x.next().row(2);
        x.next().col(3);
        x.gamma_map().assign(static_cast<std::size_t>(words), 0xAAAAAAAAAAAAAAAAULL);
      }
      return m;
    };
    msg::DecisionRequest less = request(few), more = request(few + 1);
    long asked = 0, sent_neighbours = 0;
    const int warm = 100;
    double cpu0 = -1;
    Clock::time_point t0{};
    for (int k = 0; k < warm + rounds; ++k) {
      if (k == warm) {
        cpu0 = proc::host_busy_seconds();
        t0 = Clock::now();
      }
      const int ask = std::clamp(whole + (one_more(rng) ? 1 : 0), 1, n);
      std::iota(order.begin(), order.end(), 0);
      for (int q = 0; q < ask; ++q) std::swap(order[static_cast<std::size_t>(q)],
                                              order[static_cast<std::size_t>(q + static_cast<int>(rng() % static_cast<unsigned>(n - q)))]);
      for (int q = 0; q < ask; ++q) {
        const int to = order[static_cast<std::size_t>(q)];
        // As many neighbours' maps as the fleet's requests carried on average: the whole part,
        // and one more as often as the fraction says.
        const int nb = static_cast<int>(std::floor(static_cast<double>(asked + 1) * neighbours) -
                                        std::floor(static_cast<double>(asked) * neighbours));
        ++asked;
        msg::DecisionRequest& m = nb > few ? more : less;
        sent_neighbours += static_cast<long>(m.neighbours().size());
        m.header(dds::stamp(1, 0, k, 0));
        m.agent(static_cast<std::int16_t>(to));
        got[static_cast<std::size_t>(to)] = 0;
        w[static_cast<std::size_t>(to)]->write(&m);
      }
      for (int left = ask; left > 0;) {
        if (!bus.wait(2.0)) throw dds::DdsError("bench bare fleet: no answer within 2 s");
        bus.check_stop();  // a stop makes every wait return at once: never a busy loop
        for (int q = 0; q < ask; ++q) {
          const auto a = static_cast<std::size_t>(order[static_cast<std::size_t>(q)]);
          dds::drain<msg::GammaDecision>(r[a], [&](const msg::GammaDecision& x) {
            if (x.gamma_map().size() != static_cast<std::size_t>(words))
              throw dds::DdsError("bench bare fleet: pong " + std::to_string(a) + " answered with a map of " +
                                  std::to_string(x.gamma_map().size()) + " words, not " + std::to_string(words));
            if (x.header().tick() == k && !got[a]) {
              got[a] = 1;
              --left;
            }
          });
        }
      }
    }
    b.rounds = rounds;
    b.neighbours = asked > 0 ? static_cast<double>(sent_neighbours) / static_cast<double>(asked) : 0;
    b.words = words;
    b.us_per_round = std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / rounds;
    const double cpu1 = proc::host_busy_seconds();
    if (cpu0 >= 0 && cpu1 >= cpu0) b.host_cpu_us_per_round = (cpu1 - cpu0) * 1e6 / rounds;
  } catch (...) {
    stop(true);
    throw;
  }
  stop(false);
  return b;
}

}  // namespace

// The bench's own processes (its pongs, its bare fleet) measure plain Fast DDS: without
// security unless a folder of `security init` is given.
Scenario bench_scenario(const Common& c) {
  Scenario s = c.load();
  if (s.network.security.empty()) s.network.security_enabled = false;
  return s;
}

int run_pong(const Common& c, int domain, int id, int words) {
  const Scenario s = bench_scenario(c);
  if (id >= 0) return bare_pong(s, domain, id, words);
  dds::Bus bus(domain, s.network, "bench-pong");
  auto* r = bus.reader(topic(TopicId::BenchPing));
  auto* w = bus.writer(topic(TopicId::BenchPong));
  const auto until = Clock::now() + std::chrono::seconds(60);
  for (bool done = false; !done && Clock::now() < until;) {
    bus.wait(1.0);
    bus.check_stop();
    dds::drain<msg::AgentStatus>(r, [&](const msg::AgentStatus& m) {
      if (m.header().tick() < 0) {
        done = true;
        return;
      }
      w->write(const_cast<msg::AgentStatus*>(&m));
    });
  }
  return 0;
}

int run_bare_fleet(const Common& c, int domain, const BareFleetArgs& a) {
  const Scenario s = bench_scenario(c);
  const BareFleet b = bare_fleet(s, domain, a.agents, a.requests, a.rounds, a.neighbours, a.words);
  nlohmann::json j = {{"rounds", b.rounds}, {"us_per_round", b.us_per_round}, {"host_cpu_us_per_round", b.host_cpu_us_per_round},
                      {"neighbours_per_request", b.neighbours}, {"map_words", b.words}};
  std::cout << j.dump() << std::endl;
  return 0;
}

namespace {

// A bare fleet of n in a process of its own (run_bare_fleet), with the fleet's scenario and
// agents.count, so that it resolves network.heartbeat_period as the fleet's processes do.
BareFleet bare_fleet_process(const Common& c, int domain, int n, double per_round, int rounds, double neighbours,
                             int words) {
  std::string cmd = "timeout 300 " + self_exe() + " dds-pong --log-level warn --domain " + std::to_string(domain) +
                    " --bare-fleet " + std::to_string(n) + " --requests " + std::to_string(std::max(1.0, per_round)) +
                    " --rounds " + std::to_string(rounds) + " --neighbours " + std::to_string(neighbours) +
                    " --words " + std::to_string(words);
  if (!c.scenario.empty()) cmd += " --scenario " + c.scenario;
  for (const auto& x : c.sets) cmd += " --set '" + x + "'";
  cmd += " --set agents.count=" + std::to_string(n);
  const auto j = json_of(cmd, "the bare fleet of " + std::to_string(n));
  BareFleet b;
  b.rounds = j["rounds"].get<int>();
  b.us_per_round = j["us_per_round"].get<double>();
  b.host_cpu_us_per_round = j["host_cpu_us_per_round"].get<double>();
  b.neighbours = j["neighbours_per_request"].get<double>();
  b.words = j["map_words"].get<int>();
  return b;
}

struct Spread {
  double median = 0, min = 0, max = 0;
};

Spread spread(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return {n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2, v.front(), v.back()};
}

nlohmann::json to_json(const Spread& x) { return {{"median", x.median}, {"min", x.min}, {"max", x.max}}; }

// One run of a fleet with what it is measured against: the round trip
// just before it, and its bare fleet just after.
// The runtime's own work: a fleet's episodes in one process, without DDS, each decision
// round's requests and answers through the very conversions the fleet's processes make (the
// world's request message, the agent's checked request, its decision, its answer message, the
// world's checked answer), the world's simulation between rounds included; on one core, per
// round. A fleet must add at least this to its bare fleet, whose messages carry no model.
class CodecFleet : public Fleet {
 public:
  CodecFleet(const Scenario& s, const Grid& g) : s_(s), g_(g), maps_(static_cast<std::size_t>(s.agents.count), CellSet(g.cells())) {
    for (int i = 0; i < s.agents.count; ++i)
      agents_.push_back(std::make_unique<AgentCore>(g, i, make_untrained_policy(Algorithm::Miq, s.decision.tie_break, g, i)));
  }
  void start(const World& w) override {
    for (auto& a : agents_) a->start(w.episode(), EpisodeMode::Untrained, w.positions(), w.alive_mask());
  }
  void decide(const std::vector<DecisionTask>& tasks, std::vector<Decision>& decisions, std::vector<const CellSet*>& maps) override {
    decisions.clear();
    maps.clear();
    for (const DecisionTask& t : tasks) {
      request_.header(dds::stamp(1, 0, t.request.tick, dds::kSenderWorld));
      dds::request_msg(t, request_);
      AgentCore& a = *agents_[static_cast<std::size_t>(t.agent)];
      const DecisionRequest req = dds::request_of(request_, g_, s_.agents.count, t.agent, views_, nb_maps_, alive_);
      const Decision d = a.decide(req);
      answer_.header(dds::stamp(1, 0, t.request.tick, static_cast<std::int16_t>(t.agent)));
      dds::decision_msg(d, a.map(), t.request.round, answer_);
      CellSet& buf = maps_[static_cast<std::size_t>(t.agent)];
      decisions.push_back(dds::decision_of(answer_, g_, buf));
      maps.push_back(&buf);
    }
  }
  void end_tick() override {}
  void finish(const EpisodeResult&, const World&) override {}

 private:
  const Scenario& s_;
  const Grid& g_;
  std::vector<std::unique_ptr<AgentCore>> agents_;
  std::vector<CellSet> maps_, nb_maps_;
  std::vector<NeighbourView> views_;
  std::vector<char> alive_;
  msg::DecisionRequest request_;
  msg::GammaDecision answer_;
};

struct OwnWork {
  double us_per_round = 0;
  long rounds = 0;
  std::vector<std::string> hashes;  // each episode's trajectory hash: the fleet's, bit for bit
};

// The fleet's scenario (`agents` on `side` x `side`), the untrained episodes of its first
// `episodes` initial conditions, as the bench's fleets run them; the best of three passes.
OwnWork own_work(const Common& c, int agents, double side, int episodes) {
  std::vector<std::string> sets = c.sets;
  sets.insert(sets.end(), {"agents.count=" + std::to_string(agents), "area.width=" + std::to_string(side),
                           "area.height=" + std::to_string(side)});
  const Scenario s = load_scenario(c.scenario, sets);
  const Grid g(s.area.width, s.area.height, s.sensing_radius);
  World world(s, g);
  CodecFleet fleet(s, g);
  OwnWork best;
  for (int pass = 0; pass < 3; ++pass) {
    long rounds = 0;
    std::vector<std::string> hashes;
    const auto t0 = Clock::now();
    for (int k = 0; k < episodes; ++k) {
      EpisodeOptions opt;
      opt.episode = k;
      const EpisodeResult r = run_episode(s, g, world, fleet, initial_positions(s, s.seed, static_cast<std::uint64_t>(k)), opt);
      rounds += r.rounds;
      hashes.push_back(hex64(r.hash));
    }
    const double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / static_cast<double>(rounds);
    if (pass == 0 || us < best.us_per_round) best = OwnWork{us, rounds, std::move(hashes)};
  }
  return best;
}

struct Turn {
  RoundTrip rt;
  FleetFigure fleet;
  bool has_bare = false;
  BareFleet bare;
  OwnWork own;
};

// The goals (issue 21), at N = 10 and N = 30, on the medians of the turns: the fleet within
// 1.15 x its bare fleet (the same messages with nothing else) and within 1.5 x the latency
// floor (a round with no overhead at all).
constexpr double kGoalFleetToBare = 1.15;
constexpr double kGoalFleetToFloor = 1.5;
// Fleets of up to this many agents run --turns times (the goals' sizes); larger ones once.
constexpr int kTurnsUpTo = 30;

}  // namespace

int run_bench_dds(const Common& user, int episodes, std::vector<int> agents, int turns) {
  // Every figure but the security ones is of plain fleets (security.enabled: false), as
  // the latency floor and the bare fleet are; the security section measures the default.
  Common c = user;
  c.sets.push_back("security.enabled=false");
  const Scenario s = c.load();
  const int domain = dds::reserve_domain();
  if (s.network.transport == Transport::ShmUdp) dds::clean_shared_memory();
  // The headline round trip, before everything else: the N = 3 fleet's of the first turn,
  // and what the loss and security figures are measured against.
  const RoundTrip rt = ping(s, domain, 2000);
  // The N = 3 fleet on the scenario's own area, then fleets on areas that grow with them
  // (10 on 100 m, 30 on 150 m, 90 on 270 m; others 30 m x sqrt(N): 100 on 300 m). Above 10
  // agents launch starts a discovery server of the run's own; above 118 it refuses
  // (docs/architecture.md).
  std::sort(agents.begin(), agents.end());
  agents.erase(std::unique(agents.begin(), agents.end()), agents.end());
  agents.erase(std::remove(agents.begin(), agents.end(), 3), agents.end());
  agents.insert(agents.begin(), 3);
  // Turn 1 runs every fleet; turns 2.. again each fleet of up to 30 agents, so that the
  // goals' ratios are medians of runs taken in turn, each against the round trip measured
  // just before it (this machine's speed drifts by tens of percent within minutes).
  std::vector<Turn> first;                // turn 1, one per fleet that ran
  std::map<int, std::vector<Turn>> runs;  // every turn of the fleets of up to 30 agents
  // What did not run: turn 1's fleets are rows of their own; later turns and bare fleets are
  // listed apart, the rest of their fleet's figures stand.
  std::vector<std::pair<int, std::string>> failed;
  std::vector<std::tuple<int, int, std::string>> missing;  // agents, turn, why
  for (int t = 0; t < turns; ++t)
    for (int n : agents) {
      if (t > 0 && n > kTurnsUpTo) continue;
      const double side = n == 3 ? s.area.width : n == 10 ? 100 : n == 30 ? 150 : n == 90 ? 270 : 10 * std::round(3 * std::sqrt(n));
      // Long enough runs that a fleet's start (its first episodes after discovery run up to
      // 20 % slower per tick) weighs little, as the bare fleet leaves out its first 100 rounds:
      // 16 episodes by default (30 agents: 7,000 rounds), larger fleets 2.
      const int eps = n <= kTurnsUpTo ? 2 * episodes : std::max(2, episodes / 4);
      Turn x;
      try {
        x.rt = t == 0 && n == 3 ? rt : ping(s, domain, 1000);
        x.fleet = fleet(c, n, side, eps);
      } catch (const std::exception& e) {
        // A stop signal ends the bench (exit 128 + signal); it is not a fleet that failed.
        if ((n == 3 && t == 0) || proc::stop_requested()) throw;
        if (t == 0) failed.emplace_back(n, e.what());
        else missing.emplace_back(n, t + 1, e.what());
        continue;
      }
      if (x.fleet.profile.is_object()) {
        try {
          // The fleet's messages: its requests' average neighbours, its area's map size.
          const int words = static_cast<int>(CellSet(Grid(side, side, s.sensing_radius).cells()).words().size());
          x.bare = bare_fleet_process(c, domain, n, x.fleet.profile["requests_per_round"].get<double>(), 3000,
                                      x.fleet.profile["neighbours_per_request"].get<double>(), words);
          x.has_bare = true;
        } catch (const std::exception& e) {
          if (proc::stop_requested()) throw;
          missing.emplace_back(n, t + 1, std::string("its bare fleet: ") + e.what());
        }
        x.own = own_work(c, n, side, eps);
        if (n <= kTurnsUpTo) runs[n].push_back(x);
      }
      if (t == 0) first.push_back(x);
    }
  // The cost of a lossy network: the N = 3 fleet over UDP only, then with Fast DDS's test
  // transport dropping 10 % and 30 % of the RTPS data messages (reliable QoS recovers them;
  // the results are bit-identical, tests/test_dds.cpp).
  std::vector<std::pair<double, FleetFigure>> lossy;
  for (double p : {0.0, 0.1, 0.3})
    lossy.emplace_back(p, fleet(c, 3, s.area.width, std::max(1, episodes / 4),
                                {"network.transport=udp", "network.test_loss=" + std::to_string(p)}));
  // The cost of DDS Security (docs/security.md): the round trip with a fresh folder of the
  // default level, and fleets as launch runs them by default (its own identities,
  // authentication and access control) at N = 3 and N = 10 against plain fleets, in turns
  // (plain, secured, plain, secured: the machine's drift falls on both); at N = 3 also
  // signed and encrypted fleets once.
  const std::string sec_dir = "/tmp/uavcov-bench-security-" + std::to_string(::getpid());
  std::filesystem::remove_all(sec_dir);
  dds::security::InitOptions so;
  so.agents = 3;
  dds::security::init(sec_dir, so);
  Scenario secured = s;
  secured.network.security_enabled = true;
  secured.network.security = sec_dir;
  const RoundTrip rt_sec = ping(secured, domain, 2000);
  std::filesystem::remove_all(sec_dir);
  struct Level {
    int agents;
    std::string level;  // "plain", "authenticated", "signed", "encrypted"
    std::vector<double> us_per_tick;
    std::vector<double> startup_s;  // launch's start to the run's
  };
  std::vector<Level> levels;
  auto add = [&](int n, const std::string& level, const FleetFigure& f) {
    for (Level& l : levels)
      if (l.agents == n && l.level == level) {
        l.us_per_tick.push_back(f.wall_s * 1e6 / static_cast<double>(f.ticks));
        l.startup_s.push_back(f.startup_s);
        return;
      }
    levels.push_back({n, level, {f.wall_s * 1e6 / static_cast<double>(f.ticks)}, {f.startup_s}});
  };
  const std::vector<std::string> secure = {"security.enabled=true", "security.dir="};
  for (int rep = 0; rep < 2; ++rep)
    for (int n : {3, 10}) {
      const double side = n == 3 ? s.area.width : 100;
      add(n, "plain", fleet(c, n, side, episodes));
      add(n, "authenticated", fleet(c, n, side, episodes, secure));
    }
  add(3, "signed", fleet(c, 3, s.area.width, episodes, {"security.enabled=true", "security.dir=", "security.protection=sign"}));
  add(3, "encrypted", fleet(c, 3, s.area.width, episodes, {"security.enabled=true", "security.dir=", "security.protection=encrypt"}));
  // The cost of a recording (docs/recording.md): plain fleets of N = 3 and 10 without and
  // with launch --record, four times in turns (without, with, ...), each a run of some
  // seconds: the cost per tick of a run that records, not of its first milliseconds or of the
  // machine's moods (40 episodes of 3 agents fly in 0.5 s here, where two plain runs in a row
  // differed by 15 %). 38 x --episodes at N = 3 and 15 x at N = 10: with the default 8,
  // 304 and 120 episodes, about 4 s of run each.
  const int rec_episodes = std::max(40, episodes);
  auto recorded_episodes = [&](int n) { return (n == 3 ? 38 : 15) * episodes; };
  constexpr int kRecordTurns = 6;
  struct Recorded {
    int agents;
    int episodes;
    std::vector<double> plain_us, recorded_us, bytes_per_episode, finish_s;
    std::vector<double> turn_ratios;  // each turn's recorded run over the plain run just before it
    std::vector<std::string> failed;  // recordings that did not complete, and why
  };
  std::vector<Recorded> recorded;
  const std::string rec_file = "/tmp/uavcov-bench-recording-" + std::to_string(::getpid()) + ".mcap";
  for (int n : {3, 10}) {
    const int n_episodes = recorded_episodes(n);
    Recorded r{n, n_episodes, {}, {}, {}, {}, {}, {}};
    const double side = n == 3 ? s.area.width : 100;
    for (int rep = 0; rep < kRecordTurns; ++rep) {
      const FleetFigure p = fleet(c, n, side, n_episodes);
      r.plain_us.push_back(p.wall_s * 1e6 / static_cast<double>(p.ticks));
      FleetFigure w;
      try {
        w = fleet(c, n, side, n_episodes, {}, rec_file);
      } catch (const std::exception& e) {
        if (proc::stop_requested()) throw;
        std::filesystem::remove(rec_file);
        r.failed.push_back(std::string("the recorded fleet did not run: ") + e.what());
        continue;
      }
      std::filesystem::remove(rec_file);
      // A recording that did not complete (its recorder died: Fast DDS 2.9.1's PDP.cpp:1140
      // abort was seen once) is no figure of a recording's cost: said, and left out.
      if (!w.recording.is_object() || !w.recording.value("ok", false)) {
        if (proc::stop_requested()) throw proc::Stopped();
        r.failed.push_back(w.recording.is_object() ? w.recording.value("error", w.recording.dump()) : "no recording");
        continue;
      }
      r.recorded_us.push_back(w.wall_s * 1e6 / static_cast<double>(w.ticks));
      r.turn_ratios.push_back(r.recorded_us.back() / r.plain_us.back());
      r.bytes_per_episode.push_back(w.recording["bytes"].get<double>() / n_episodes);
      if (w.recording.contains("finish_s")) r.finish_s.push_back(w.recording["finish_s"].get<double>());
    }
    recorded.push_back(r);
  }
  // The cost of a live viewer (docs/guide.md, "Watching a fleet"): the same plain fleets
  // without and with launch --view, in turns. A viewed run whose viewer saw no frame is no
  // figure of a viewer's cost: said, and left out.
  struct Viewed {
    int agents;
    std::vector<double> plain_us, viewed_us, frames;
    std::vector<std::string> failed;
  };
  std::vector<Viewed> viewed;
  for (int n : {3, 10}) {
    Viewed v{n, {}, {}, {}, {}};
    const double side = n == 3 ? s.area.width : 100;
    for (int rep = 0; rep < 3; ++rep) {
      const FleetFigure p = fleet(c, n, side, rec_episodes);
      v.plain_us.push_back(p.wall_s * 1e6 / static_cast<double>(p.ticks));
      const FleetFigure w = fleet(c, n, side, rec_episodes, {}, "", true);
      const int frames = w.view.is_object() ? w.view.value("frames", 0) : 0;
      if (frames == 0) {
        v.failed.push_back(w.view.is_object() ? "the viewer saw no frame: " + w.view.dump() : "no viewer");
        continue;
      }
      v.viewed_us.push_back(w.wall_s * 1e6 / static_cast<double>(w.ticks));
      v.frames.push_back(frames);
    }
    viewed.push_back(v);
  }
  nlohmann::json j;
  j["transport"] = s.network.transport == Transport::Udp ? "udp" : "shm_udp";
  j["round_trip_us"] = {{"p50", rt.p50_us}, {"p90", rt.p90_us}, {"mean", rt.mean_us}, {"samples", rt.samples},
                        {"write_p50", rt.write_p50_us}, {"host_cpu_per_round_trip", rt.host_cpu_us}};
  const long cores = ::sysconf(_SC_NPROCESSORS_ONLN);
  // A fleet's ratios, against the round trip measured just before it.
  const auto ratios = [&](const Turn& x) {
    const FleetFigure& f = x.fleet;
    const RoundTrip& r = x.rt;
    const double per_tick = f.wall_s * 1e6 / static_cast<double>(f.ticks);
    const double per_round = f.wall_s * 1e6 / static_cast<double>(f.rounds);
    nlohmann::json o = {{"agents", f.agents}, {"area_m", f.area}, {"episodes", f.episodes}, {"wall_s", f.wall_s},
                        {"ticks", f.ticks}, {"rounds", f.rounds}, {"discovery_s", f.discovery_s},
                        {"rounds_per_episode", static_cast<double>(f.rounds) / f.episodes},
                        {"round_trip_us", r.p50_us},
                        {"wall_us_per_tick", per_tick}, {"wall_us_per_round", per_round},
                        {"tick_to_round_trip", per_tick / r.p50_us}, {"round_to_round_trip", per_round / r.p50_us},
                        {"wall_profile", f.profile}, {"wall_profile_warm", f.profile_warm}};
    // The floor of a round with no overhead at all: the bare round trip, plus the world's
    // further writes (its requests go out one after the other), so per tick:
    // rounds/tick x (RTT + (requests/round - 1) x one write).
    if (f.profile.is_object()) {
      const double rpt = f.profile["rounds_per_tick"].get<double>();
      const double rpr = f.profile["requests_per_round"].get<double>();
      o["tick_floor_to_round_trip"] = rpt * (r.p50_us + (rpr - 1) * r.write_p50_us) / r.p50_us;
      // And the floor of the CPU it needs: each request and its answer are the two messages
      // of a bare round trip, on every core at once.
      if (r.host_cpu_us > 0)
        o["tick_cpu_floor_to_round_trip"] = rpt * rpr * r.host_cpu_us / static_cast<double>(cores) / r.p50_us;
      if (x.has_bare)
        o["bare_fleet"] = {{"rounds", x.bare.rounds}, {"us_per_round", x.bare.us_per_round},
                           {"neighbours_per_request", x.bare.neighbours}, {"map_words", x.bare.words},
                           {"tick_to_round_trip", x.bare.us_per_round * rpt / r.p50_us},
                           {"host_cpu_us_per_round", x.bare.host_cpu_us_per_round}};
      if (x.own.rounds > 0) {
        o["own_work_us_per_round"] = x.own.us_per_round;
        // The same episodes as the fleet's, or the figure means nothing.
        o["own_work_matches_fleet"] = x.own.hashes == f.hashes;
      }
    }
    return o;
  };
  nlohmann::json fl = nlohmann::json::array();
  for (const auto& x : first) fl.push_back(ratios(x));
  for (const auto& [n, why] : failed) fl.push_back({{"agents", n}, {"error", why}});
  j["fleets"] = fl;
  // The medians of the turns: the goals are judged on these.
  nlohmann::json it = nlohmann::json::array();
  for (const auto& [n, xs] : runs) {
    std::vector<double> rtt, fleet_r, bare_r, over, to_floor, bare_floor, own, in_episode;
    nlohmann::json each = nlohmann::json::array();
    for (const auto& x : xs) {
      const nlohmann::json o = ratios(x);
      each.push_back(o);
      rtt.push_back(x.rt.p50_us);
      fleet_r.push_back(o["tick_to_round_trip"].get<double>());
      if (o.contains("tick_floor_to_round_trip"))
        to_floor.push_back(fleet_r.back() / o["tick_floor_to_round_trip"].get<double>());
      if (!o.contains("bare_fleet")) continue;
      bare_r.push_back(o["bare_fleet"]["tick_to_round_trip"].get<double>());
      over.push_back(fleet_r.back() / bare_r.back());
      if (o.contains("own_work_us_per_round") && o["own_work_matches_fleet"].get<bool>())
        own.push_back(o["own_work_us_per_round"].get<double>() / o["bare_fleet"]["us_per_round"].get<double>());
      // In episodes only (the world's own clock, first tick to report): without the protocol
      // between episodes (report, reward, statuses, the next start).
      if (o["wall_profile"].is_object())
        in_episode.push_back(o["wall_profile"]["us_per_tick"].get<double>() / x.rt.p50_us / bare_r.back());
      if (o.contains("tick_floor_to_round_trip"))
        bare_floor.push_back(bare_r.back() / o["tick_floor_to_round_trip"].get<double>());
    }
    nlohmann::json e = {{"agents", n}, {"turns", xs.size()}, {"round_trip_us", to_json(spread(rtt))},
                        {"tick_to_round_trip", to_json(spread(fleet_r))}, {"runs", each}};
    if (!to_floor.empty()) e["fleet_to_floor"] = to_json(spread(to_floor));
    if (!bare_r.empty()) {
      e["bare_tick_to_round_trip"] = to_json(spread(bare_r));
      e["fleet_to_bare"] = to_json(spread(over));
    }
    if (!bare_floor.empty()) e["bare_to_floor"] = to_json(spread(bare_floor));
    if (!own.empty()) e["own_work_to_bare"] = to_json(spread(own));
    if (!in_episode.empty()) e["fleet_in_episodes_to_bare"] = to_json(spread(in_episode));
    it.push_back(e);
  }
  j["in_turn"] = it;
  nlohmann::json ms = nlohmann::json::array();
  for (const auto& [n, t, why] : missing) ms.push_back({{"agents", n}, {"turn", t}, {"error", why}});
  j["not_run"] = ms;
  nlohmann::json tl = nlohmann::json::array();
  const double base = lossy.front().second.wall_s * 1e6 / static_cast<double>(lossy.front().second.ticks);
  for (const auto& [p, f] : lossy) {
    const double per_tick = f.wall_s * 1e6 / static_cast<double>(f.ticks);
    tl.push_back({{"test_loss", p}, {"episodes", f.episodes}, {"ticks", f.ticks}, {"wall_us_per_tick", per_tick},
                  {"tick_to_udp_tick", per_tick / base}, {"tick_to_round_trip", per_tick / rt.p50_us}});
  }
  j["transport_loss"] = tl;
  nlohmann::json sl = nlohmann::json::array();
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : (v[v.size() / 2 - 1] + v[v.size() / 2]) / 2;
  };
  for (const Level& l : levels) {
    double plain = 0;
    for (const Level& p : levels)
      if (p.agents == l.agents && p.level == "plain") plain = median(p.us_per_tick);
    sl.push_back({{"agents", l.agents}, {"level", l.level}, {"wall_us_per_tick", l.us_per_tick},
                  {"median_us_per_tick", median(l.us_per_tick)}, {"tick_ratio_to_plain", median(l.us_per_tick) / plain},
                  {"startup_s", l.startup_s}});
  }
  j["security"] = {{"round_trip_us", {{"p50", rt_sec.p50_us}, {"p90", rt_sec.p90_us}, {"mean", rt_sec.mean_us}}},
                   {"round_trip_ratio", rt_sec.p50_us / rt.p50_us},
                   {"fleets", sl}};
  nlohmann::json rl = nlohmann::json::array();
  for (const Recorded& r : recorded) {
    nlohmann::json e = {{"agents", r.agents}, {"plain_us_per_tick", r.plain_us}, {"recorded_us_per_tick", r.recorded_us},
                        {"failed", r.failed}};
    e["episodes"] = r.episodes;
    // The noise floor: how far apart the plain runs alone were (slowest / fastest).
    if (!r.plain_us.empty())
      e["plain_spread"] = *std::max_element(r.plain_us.begin(), r.plain_us.end()) /
                          *std::min_element(r.plain_us.begin(), r.plain_us.end());
    if (!r.recorded_us.empty()) {
      // The cost: the median over the turns of a recorded run against the plain run just
      // before it (the machine's slow drifts cancel within a turn); the medians' ratio beside it.
      e["tick_ratio"] = median(r.turn_ratios);
      e["turn_ratios"] = r.turn_ratios;
      e["medians_ratio"] = median(r.recorded_us) / median(r.plain_us);
      e["bytes_per_episode"] = median(r.bytes_per_episode);
      if (!r.finish_s.empty()) e["finish_s"] = median(r.finish_s);
    }
    rl.push_back(e);
  }
  j["recording"] = rl;
  nlohmann::json vl = nlohmann::json::array();
  for (const Viewed& v : viewed) {
    nlohmann::json e = {{"agents", v.agents}, {"plain_us_per_tick", v.plain_us}, {"viewed_us_per_tick", v.viewed_us},
                        {"frames", v.frames}, {"episodes", rec_episodes}, {"failed", v.failed}};
    if (!v.viewed_us.empty()) e["tick_ratio"] = median(v.viewed_us) / median(v.plain_us);
    vl.push_back(e);
  }
  j["view"] = vl;
  if (c.json) {
    std::cout << j.dump() << std::endl;
    return 0;
  }
  std::printf("bare Fast DDS round trip (2 processes, %s): p50 %.1f us, p90 %.1f us, mean %.1f us (%d samples); "
              "one write() p50 %.1f us; host CPU %.1f us per round trip\n",
              j["transport"].get<std::string>().c_str(), rt.p50_us, rt.p90_us, rt.mean_us, rt.samples, rt.write_p50_us,
              rt.host_cpu_us);
  std::printf("turn 1 (tick/RTT and round/RTT against a round trip measured just before each fleet):\n");
  std::printf("%-8s %-10s %9s %10s %14s %14s %14s %10s %12s %12s %12s\n", "agents", "area", "episodes", "ticks",
              "rounds/episode", "us/sim-tick", "us/round", "RTT us", "tick/RTT", "round/RTT", "discovery s");
  for (const auto& f : fl) {
    if (f.contains("error")) {
      std::printf("%-8d did not run: %s\n", f["agents"].get<int>(), f["error"].get<std::string>().c_str());
      continue;
    }
    std::printf("%-8d %-10s %9d %10ld %14.1f %14.1f %14.1f %10.1f %12.3f %12.2f %12.2f\n", f["agents"].get<int>(),
                (std::to_string(static_cast<int>(f["area_m"].get<double>())) + " m").c_str(), f["episodes"].get<int>(),
                f["ticks"].get<long>(), f["rounds_per_episode"].get<double>(), f["wall_us_per_tick"].get<double>(),
                f["wall_us_per_round"].get<double>(), f["round_trip_us"].get<double>(), f["tick_to_round_trip"].get<double>(),
                f["round_to_round_trip"].get<double>(), f["discovery_s"].get<double>());
  }
  std::printf("goals (medians of the turns below): at N = 10 and N = 30, fleet/bare <= %.2f and fleet tick <= %.1f x "
              "the latency floor\n", kGoalFleetToBare, kGoalFleetToFloor);
  std::printf("\nWhere the world's wall time goes, per round (us; first: requests written to the first decision taken,\n"
              "barrier: the first decision to the last) and per simulated tick:\n");
  std::printf("(floor: rounds/tick x (RTT + (req/round - 1) x one write), a round with no overhead at all, / RTT)\n");
  std::printf("(CPU floor: rounds/tick x req/round x the host CPU of a bare round trip / cores, / RTT)\n");
  std::printf("(host CPU: the whole host's busy CPU time per round, all processes; cores busy: of %ld)\n", cores);
  std::printf("%-8s %10s %10s %10s %10s %10s %10s %10s %10s %10s %10s %12s %11s\n", "agents", "req/round", "rounds/tick",
              "fan-out", "first", "barrier", "between", "dec-ticks", "us/tick", "floor/RTT", "CPU floor", "host CPU us",
              "cores busy");
  for (const auto& f : fl) {
    if (f.contains("error") || !f.contains("wall_profile") || f["wall_profile"].is_null()) continue;
    const auto& p = f["wall_profile"];
    const auto& r = p["us_per_round"];
    const auto num = [&](const char* k) { return p[k].is_number() ? p[k].get<double>() : -1.0; };
    std::printf("%-8d %10.2f %10.3f %10.1f %10.1f %10.1f %10.1f %10.3f %10.1f %10.3f %10.3f %12.0f %11.2f\n",
                f["agents"].get<int>(),
                p["requests_per_round"].get<double>(), p["rounds_per_tick"].get<double>(), r["fanout"].get<double>(),
                r["first_decision"].get<double>(), r["barrier"].get<double>(), r["between_rounds"].get<double>(),
                p["decision_ticks_per_tick"].get<double>(),
                p["us_per_tick"].get<double>(),
                f["tick_floor_to_round_trip"].get<double>(), f.value("tick_cpu_floor_to_round_trip", -1.0),
                num("host_cpu_us_per_round"), num("host_cores_busy"));
  }
  std::printf("\nThe same messages with nothing else: N pong processes that answer on the listener thread, asked as\n"
              "many per round as the fleet's world asked, at random, with DecisionRequests of as many neighbours'\n"
              "maps as the fleet's on average, and answer with a GammaDecision of its map size (uavcov's QoS,\n"
              "transport and heartbeat period); per tick: x the fleet's rounds per tick:\n");
  std::printf("(own work: the runtime's own work per round, the same episodes in one process without DDS, each\n"
              "request and answer through the fleet's conversions and the world's simulation between rounds)\n");
  std::printf("%-8s %10s %10s %6s %12s %12s %12s %14s %14s %12s\n", "agents", "req/round", "neighbours", "words", "us/round",
              "tick/RTT", "fleet/bare", "host CPU us", "own work us", "own/bare");
  for (const auto& f : fl) {
    if (!f.contains("bare_fleet")) continue;
    const auto& b = f["bare_fleet"];
    const double own = f.value("own_work_matches_fleet", false) ? f.value("own_work_us_per_round", -1.0) : -1.0;
    std::printf("%-8d %10.2f %10.2f %6d %12.1f %12.3f %12.2f %14.0f %14.1f %12.3f\n", f["agents"].get<int>(),
                f["wall_profile"]["requests_per_round"].get<double>(), b["neighbours_per_request"].get<double>(),
                b["map_words"].get<int>(), b["us_per_round"].get<double>(),
                b["tick_to_round_trip"].get<double>(),
                f["tick_to_round_trip"].get<double>() / b["tick_to_round_trip"].get<double>(),
                b["host_cpu_us_per_round"].get<double>(), own, own / b["us_per_round"].get<double>());
  }
  std::printf("\nIn turn, %d turns (each: a round trip, the fleet, its bare fleet; a turn's ratios against its own\n"
              "round trip); median [min, max]:\n", turns);
  std::printf("(in episodes: the fleet per tick by the world's clock from each episode's first tick to its report,\n"
              "without the protocol between episodes; own work: the runtime's own work per round, above)\n");
  std::printf("%-8s %6s %22s %24s %24s %20s %20s %20s %20s %20s  %s\n", "agents", "turns", "RTT us", "fleet tick/RTT",
              "bare tick/RTT", "fleet/bare", "in episodes/bare", "own work/bare", "fleet/floor", "bare/floor", "goal");
  const auto cell = [](const nlohmann::json& x, const char* fmt) {
    char b[96];
    std::snprintf(b, sizeof b, fmt, x["median"].get<double>(), x["min"].get<double>(), x["max"].get<double>());
    return std::string(b);
  };
  for (const auto& e : it) {
    const int n = e["agents"].get<int>();
    std::string verdict = "-";
    if ((n == 10 || n == 30) && e.contains("fleet_to_bare") && e.contains("fleet_to_floor")) {
      const bool bare_ok = e["fleet_to_bare"]["median"].get<double>() <= kGoalFleetToBare;
      const bool floor_ok = e["fleet_to_floor"]["median"].get<double>() <= kGoalFleetToFloor;
      verdict = bare_ok && floor_ok ? "met" : std::string("not met:") + (bare_ok ? "" : " fleet/bare") +
                                                  (floor_ok ? "" : " fleet/floor");
      if (!floor_ok && e.contains("bare_to_floor") && e["bare_to_floor"]["median"].get<double>() > kGoalFleetToFloor)
        verdict += " (the bare fleet alone above the floor goal)";
    }
    const auto opt = [&](const char* k) { return e.contains(k) ? cell(e[k], "%.2f [%.2f, %.2f]") : std::string("-"); };
    std::printf("%-8d %6d %22s %24s %24s %20s %20s %20s %20s %20s  %s\n", n, e["turns"].get<int>(),
                cell(e["round_trip_us"], "%.1f [%.1f, %.1f]").c_str(), cell(e["tick_to_round_trip"], "%.3f [%.3f, %.3f]").c_str(),
                e.contains("bare_tick_to_round_trip") ? cell(e["bare_tick_to_round_trip"], "%.3f [%.3f, %.3f]").c_str() : "-",
                opt("fleet_to_bare").c_str(), opt("fleet_in_episodes_to_bare").c_str(), opt("own_work_to_bare").c_str(),
                opt("fleet_to_floor").c_str(), opt("bare_to_floor").c_str(), verdict.c_str());
  }
  for (const auto& [n, t, why] : missing) std::printf("N = %d, turn %d did not run: %s\n", n, t, why.c_str());
  std::printf("\nN = 3 over UDP with Fast DDS's test transport dropping RTPS data messages:\n");
  std::printf("%-10s %9s %10s %14s %16s\n", "test_loss", "episodes", "ticks", "us/sim-tick", "x UDP, no loss");
  for (const auto& t : tl)
    std::printf("%-10.2f %9d %10ld %14.1f %16.2f\n", t["test_loss"].get<double>(), t["episodes"].get<int>(),
                t["ticks"].get<long>(), t["wall_us_per_tick"].get<double>(), t["tick_to_udp_tick"].get<double>());
  std::printf("\nDDS Security (docs/security.md): launch's default is authenticated (authentication and access control)\n");
  std::printf("round trip p50 %.1f us, p90 %.1f us: %.2f x the plain round trip\n", rt_sec.p50_us, rt_sec.p90_us,
              rt_sec.p50_us / rt.p50_us);
  std::printf("%-4s %-14s %-22s %10s %12s %-20s\n", "N", "level", "us/sim-tick (turns)", "median", "x plain",
              "start-up s (turns)");
  for (const auto& l : sl) {
    std::string ticks, starts;
    for (double x : l["wall_us_per_tick"]) ticks += (ticks.empty() ? "" : ", ") + fmt::format("{:.1f}", x);
    for (double x : l["startup_s"]) starts += (starts.empty() ? "" : ", ") + fmt::format("{:.2f}", x);
    std::printf("%-4d %-14s %-22s %10.1f %12.2f %-20s\n", l["agents"].get<int>(), l["level"].get<std::string>().c_str(),
                ticks.c_str(), l["median_us_per_tick"].get<double>(), l["tick_ratio_to_plain"].get<double>(), starts.c_str());
  }
  std::printf("goals: authenticated <= 1.2 x plain per tick at N = 3 and N = 10; start-up within 2 s at N = 3\n");
  std::printf("recording (launch --record against the same plain fleet, %d turns; x plain: the median of each turn's "
              "recorded run over its plain run):\n",
              kRecordTurns);
  std::printf("%-4s %-9s %-26s %-26s %10s %13s %16s %18s\n", "N", "episodes", "plain us/tick", "recorded us/tick",
              "x plain", "plain spread", "MB per episode", "file written in s");
  for (const auto& r : rl) {
    std::string p, w;
    for (double x : r["plain_us_per_tick"]) p += (p.empty() ? "" : ", ") + fmt::format("{:.1f}", x);
    for (double x : r["recorded_us_per_tick"]) w += (w.empty() ? "" : ", ") + fmt::format("{:.1f}", x);
    if (r.contains("tick_ratio"))
      std::printf("%-4d %-9d %-26s %-26s %10.3f %13.3f %16.3f %18.2f\n", r["agents"].get<int>(), r["episodes"].get<int>(),
                  p.c_str(), w.c_str(), r["tick_ratio"].get<double>(), r.value("plain_spread", 0.0),
                  r["bytes_per_episode"].get<double>() / 1e6, r.value("finish_s", 0.0));
    for (const auto& f : r["failed"])
      std::printf("%-4d a recording did not complete: %s\n", r["agents"].get<int>(), f.get<std::string>().c_str());
  }
  std::printf("goal: recording adds <= 10 %% per simulated tick at N = 3 and N = 10 (the file is written after the "
              "run: the last column)\n");
  std::printf("live viewer (launch --view against the same plain fleet, in turns; %d episodes each):\n", rec_episodes);
  std::printf("%-4s %-22s %-22s %10s %18s\n", "N", "plain us/tick", "viewed us/tick", "x plain", "frames it showed");
  for (const auto& r : vl) {
    std::string p, w, f;
    for (double x : r["plain_us_per_tick"]) p += (p.empty() ? "" : ", ") + fmt::format("{:.1f}", x);
    for (double x : r["viewed_us_per_tick"]) w += (w.empty() ? "" : ", ") + fmt::format("{:.1f}", x);
    for (double x : r["frames"]) f += (f.empty() ? "" : ", ") + fmt::format("{:.0f}", x);
    if (r.contains("tick_ratio"))
      std::printf("%-4d %-22s %-22s %10.3f %18s\n", r["agents"].get<int>(), p.c_str(), w.c_str(), r["tick_ratio"].get<double>(),
                  f.c_str());
    for (const auto& x : r["failed"])
      std::printf("%-4d a viewed run left out: %s\n", r["agents"].get<int>(), x.get<std::string>().c_str());
  }
  std::printf("goal: a live viewer costs <= 5 %% per simulated tick\n");
  return 0;
}

}  // namespace uavcov::cli
