// `uavcov world`: the World of common/ driven over DDS. It owns simulated time and asks the
// agent processes only at ticks where some agent must decide (lookahead), and waits for
// exactly those answers before simulating on. An agent whose process dies (its participant lease)
// or stays silent past the deadline is lost (faults.h): the episode goes on without it.
#include <signal.h>

#include <condition_variable>
#include <exception>
#include <filesystem>
#include <mutex>
#include <thread>
#include <spdlog/spdlog.h>

#include "uavcov/dds/follower.h"
#include "uavcov/dds/inbox.h"
#include "uavcov/dds/security.h"
#include "uavcov/engine.h"
#include "uavcov/faults.h"
#include "uavcov/report.h"
#include "uavcov/actions.h"
#include "uavcov/world.h"
#include "uavcov/world/world_process.h"

namespace uavcov::runtime {
namespace {
using Clock = std::chrono::steady_clock;

std::string agent_list(const std::vector<int>& ids) {
  std::string s;
  for (int i : ids) s += (s.empty() ? "" : ", ") + std::to_string(i);
  return s;
}

// The world's states go out to observers from a thread of their own: serializing a sample and
// its UDP fragments (0.3 to 0.8 ms for 100 to 380 kB here) then happen while the world waits
// for its agents, not in its ticks (docs/recording.md, "Size and cost"). Two batches: the
// world fills one while the thread sends the other, in order, none dropped; the world waits
// for the thread only when it hands on a batch before the last one is out, and at an
// episode's end, whose last batch it sends itself before its report (observers see an
// episode's states before its end, as they did).
class StateSender {
 public:
  // Samples of kTicks states: the last batch of an episode, sent on the world's own thread,
  // holds at most that many.
  static constexpr std::size_t kTicks = 64;
  explicit StateSender(const dds::Writer<dds::TopicId::WorldState>& w)
      : w_(w), batches_{dds::StateBatch(kTicks), dds::StateBatch(kTicks)}, thread_([this] { loop(); }) {}
  ~StateSender() {
    {
      std::lock_guard<std::mutex> l(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  StateSender(const StateSender&) = delete;
  StateSender& operator=(const StateSender&) = delete;

  dds::StateBatch& filling() { return batches_[fill_]; }
  // Sends the batch filled so far: on the thread, or (`now`: the episode's end) here, after
  // every earlier one. Throws what a send threw (DdsError).
  void send(bool now) {
    std::unique_lock<std::mutex> l(mu_);
    cv_.wait(l, [this] { return !busy_; });
    rethrow();
    msg::WorldStates& m = batches_[fill_].sample();
    if (w_.passes(m)) {
      if (now) {
        l.unlock();
        w_.send_passed(m);
        l.lock();
        batches_[fill_].clear();
        return;
      }
      busy_ = true;
      sending_ = fill_;
      fill_ = 1 - fill_;
      l.unlock();
      cv_.notify_all();
    }
    batches_[fill_].clear();
  }

 private:
  void loop() {
    std::unique_lock<std::mutex> l(mu_);
    for (;;) {
      cv_.wait(l, [this] { return busy_ || stop_; });
      if (!busy_) return;  // stopped, nothing left to send
      l.unlock();
      try {
        w_.send_passed(batches_[sending_].sample());
      } catch (...) {
        l.lock();
        error_ = std::current_exception();
        busy_ = false;
        cv_.notify_all();
        continue;
      }
      l.lock();
      busy_ = false;
      cv_.notify_all();
    }
  }
  void rethrow() {
    if (!error_) return;
    std::exception_ptr e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
  const dds::Writer<dds::TopicId::WorldState>& w_;
  dds::StateBatch batches_[2];
  int fill_ = 0, sending_ = -1;
  std::mutex mu_;
  std::condition_variable cv_;
  bool busy_ = false, stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;  // last: it starts once everything it uses is made
};

class DdsFleet : public Fleet {
 public:
  DdsFleet(dds::Bus& bus, dds::Admission& admission, dds::Heartbeats& hb, const Scenario& s, const Grid& g, World& world)
      : bus_(bus), admission_(admission), hb_(hb), s_(s), g_(g), world_(world), schedule_(s),
        report_(bus), state_(bus), states_(state_), view_(bus), maps_(static_cast<std::size_t>(s.agents.count), CellSet(g.cells())) {
    for (int i = 0; i < s.agents.count; ++i) {
      req_.emplace_back(bus, i);
      dec_.emplace_back(bus, i, admission);
    }
  }
  // Ready only once every writer has matched every reader it will write to: samples of a
  // VOLATILE topic written before that would be lost for a late reader.
  void need(dds::MatchList& m) const {
    m.need(report_.get(), 1, "coordinator");
    const int obs = s_.network.observers;
    m.need_observed(report_.get(), 1, obs);
    m.need_observed(state_.get(), 0, obs);
    for (std::size_t i = 0; i < dec_.size(); ++i) {
      m.need(dec_[i].get(), 1, dds::security::agent_identity(static_cast<int>(i)));
      m.need(req_[i].get(), 1, dds::security::agent_identity(static_cast<int>(i)));
    }
  }

  void begin(std::uint64_t run, const dds::EpisodeStart& e) {
    run_ = run;
    episode_ = e.episode;
    mode_ = dds::mode_msg(e.mode);
    answered_.assign(maps_.size(), 0);
    paced_from_ = Clock::now();
    observed_ = state_.matched() > 0;
    kill_tick_ = e.process_faults && schedule_.role_kill_episode(FaultRole::World) == static_cast<int>(e.episode)
                     ? schedule_.role_kill_tick(FaultRole::World)
                     : -1;
    checked_ = Clock::now();
    profile_ = Profile{};
    profile_.t0 = checked_;
    profile_.cpu0 = proc::host_busy_seconds();
  }
  void start(const World&) override {}

  void decide(const std::vector<DecisionTask>& tasks, std::vector<Decision>& decisions,
              std::vector<const CellSet*>& maps) override {
    const int tick = tasks.front().request.tick, round = tasks.front().request.round;
    const auto t_begin = Clock::now();
    if (tick != profile_.last_tick) ++profile_.decision_ticks;
    profile_.last_tick = tick;
    profile_.requests += static_cast<long>(tasks.size());
    for (std::size_t k = 0; k < tasks.size(); ++k) {
      msg::DecisionRequest m;
      m.header(dds::stamp(run_, episode_, tick, dds::kSenderWorld));
      dds::request_msg(tasks[k], m);
      profile_.neighbours += static_cast<long>(m.neighbours().size());
      req_[static_cast<std::size_t>(tasks[k].agent)].send(m);
      if (observed_) relay_request(tasks[k].agent, m);
    }
    decisions.assign(tasks.size(), Decision{});
    maps.assign(tasks.size(), nullptr);
    std::vector<char> done(tasks.size(), 0);
    std::size_t got = 0;
    const auto t_sent = Clock::now();
    Clock::time_point t_first{};
    profile_.fanout += t_sent - t_begin;
    auto missing = [&] {
      std::vector<int> ids;
      for (std::size_t k = 0; k < tasks.size(); ++k)
        if (!done[k]) ids.push_back(tasks[k].agent);
      return ids;
    };
    auto lose = [&](std::size_t k, LossCause cause, const std::string& why) {
      spdlog::warn("agent {} lost at episode {} tick {}: {}; the episode goes on without it", tasks[k].agent, episode_,
                   tick, why);
      decisions[k].lost = true;
      decisions[k].lost_cause = static_cast<std::uint8_t>(cause);
      done[k] = 1;
      ++got;
    };
    // An agent's answer may wait on its neighbours' ξ answers: one second more than theirs.
    dds::WaitWatch watch(dds::Heartbeats::relay_deadline(s_.network.deadline));
    while (got < tasks.size()) {
      for (std::size_t k = 0; k < tasks.size(); ++k) {
        if (done[k]) continue;
        const int a = tasks[k].agent;
        // Only agent a's own participant answers on its topic (the admission refuses the rest).
        dec_[static_cast<std::size_t>(a)].take([&](const msg::GammaDecision& d, const dds::From& from) {
          const auto& h = d.header();
          if (!from.bound) throw dds::BadSample("not agent " + std::to_string(a) + " of this run");
          if (observed_) states_.filling().relay(dds::TopicId::Decision, a, &d, from.received_ns, from.sourced_ns);
          if (done[k] || h.episode() != episode_ || h.tick() != tick || d.round() != round) return;  // stale
          CellSet& buf = maps_[static_cast<std::size_t>(a)];
          Decision dec = dds::decision_of(d, g_, buf);
          if (dec.target != apply_action(world_.current(a), dec.action))
            throw dds::BadSample("γ decision: target is not action " + std::to_string(dec.action) + " from the agent's current point");
          decisions[k] = dec;
          maps[k] = &buf;
          answered_[static_cast<std::size_t>(a)] = 1;
          done[k] = 1;
          if (got++ == 0) t_first = Clock::now();
        });
        if (!done[k] && bus_.gone(admission_.at(dds::Members::agent(a))))
          lose(k, LossCause::Died, "its participant's lease lapsed (network.liveliness): the process is gone");
      }
      if (got == tasks.size()) break;
      bus_.check_stop();
      hb_.beat(run_, episode_, tick);
      watch.note([&] {
        return "agent(s) " + agent_list(missing()) + " to decide (episode " + std::to_string(episode_) + " tick " +
               std::to_string(tick) + ")";
      });
      if (watch.expired()) {
        for (std::size_t k = 0; k < tasks.size(); ++k)
          if (!done[k])
            lose(k, LossCause::Silent,
                 "it did not answer the decision request within network.deadline + 1 = " +
                     std::to_string(s_.network.deadline + 1) + " s");
        break;
      }
      bus_.wait(0.05);
    }
    const auto t_end = Clock::now();
    if (t_first == Clock::time_point{}) t_first = t_end;  // every asked agent was lost
    profile_.first += t_first - t_sent;
    profile_.barrier += t_end - t_first;
  }
  void end_tick() override {
    proc::note_place(episode_, world_.tick());
    publish_state();
    publish_view(nullptr);
    hb_.beat(run_, episode_);
    keep_pace();
    if (kill_tick_ >= 0 && world_.tick() >= kill_tick_) {
      spdlog::warn("scripted kill (faults.processes): the world ends itself at episode {} tick {}", episode_,
                   world_.tick());
      spdlog::default_logger()->flush();
      proc::write_exit_record(128 + SIGKILL, "scripted-kill", "faults.processes kills the world");
      ::raise(SIGKILL);
    }
    // Agents that died between their decisions: looked at ten times a second.
    const auto now = Clock::now();
    if (now - checked_ < std::chrono::milliseconds(100)) return;
    checked_ = now;
    for (int i = 0; i < s_.agents.count; ++i)
      if (world_.alive(i) && bus_.gone(admission_.at(dds::Members::agent(i)))) {
        spdlog::warn("agent {} lost at episode {} tick {}: its participant's lease lapsed (network.liveliness); the "
                     "episode goes on without it",
                     i, episode_, world_.tick());
        world_.lose(i, LossCause::Died);
      }
  }
  void killed(int agent, const World& w) override {
    // Tell the process: it ends itself (SIGKILL), as the fault script says.
    spdlog::info("scripted kill (faults.processes): agent {} at episode {} tick {}", agent, episode_, w.tick());
    msg::DecisionRequest m;
    m.header(dds::stamp(run_, episode_, w.tick(), dds::kSenderWorld));
    m.agent(static_cast<std::int16_t>(agent));
    m.reason(msg::REASON_KILLED);
    req_[static_cast<std::size_t>(agent)].send(m);
    if (observed_) relay_request(agent, m);
  }
  void finish(const EpisodeResult& r, const World& w) override {
    publish_state(true);  // the last tick's (the episode ended before its decisions), and the rest
    publish_view(&r);     // every episode's end, for a viewer's T curve and its last picture
    msg::EpisodeReport m;
    m.header(dds::stamp(run_, episode_, r.ticks - 1, dds::kSenderWorld));
    dds::report_msg(r, w, m);
    m.rejected(admission_.rejected().json());
    msg::WallProfile p;
    p.episode(seconds(Clock::now() - profile_.t0));
    p.fanout(seconds(profile_.fanout));
    p.first(seconds(profile_.first));
    p.barrier(seconds(profile_.barrier));
    p.requests(static_cast<std::int32_t>(profile_.requests));
    p.neighbours(static_cast<std::int64_t>(profile_.neighbours));
    p.decision_ticks(static_cast<std::int32_t>(profile_.decision_ticks));
    const double cpu1 = proc::host_busy_seconds();
    p.host_cpu(profile_.cpu0 >= 0 && cpu1 >= profile_.cpu0 ? cpu1 - profile_.cpu0 : -1);
    m.profile(p);
    report_.send(m);
  }

 private:
  // For observers only (EpisodeObserver::tick's moments), and only while one listens: no
  // observer, no cost.
  void publish_state(bool last = false) {
    observed_ = state_.matched() > 0;
    if (!observed_ && states_.filling().empty()) return;
    const bool full = states_.filling().add(world_, g_, run_, episode_);
    // A slow fleet's states reach a live viewer at least ten times a second.
    const auto now = Clock::now();
    if (full || last || now - state_sent_ > std::chrono::milliseconds(100)) {
      state_sent_ = now;
      states_.send(last);
    }
  }
  // A live viewer's frame (uavcov_world_view): the tick of the moment, at most 20 times a
  // second, and each episode's end (`r`); nothing while no viewer has matched.
  void publish_view(const EpisodeResult* r) {
    // The clock first: a tick without a frame due asks Fast DDS nothing.
    const auto now = Clock::now();
    if (!r && now - view_sent_ < std::chrono::milliseconds(50)) return;
    view_sent_ = now;
    if (view_.matched() == 0) return;
    msg::WorldView& v = view_msg_;
    v.header(dds::stamp(run_, episode_, world_.tick(), dds::kSenderWorld));
    v.mode(mode_);
    v.width(g_.width());
    v.height(g_.height());
    v.rows(static_cast<std::int16_t>(g_.rows()));
    v.cols(static_cast<std::int16_t>(g_.cols()));
    v.comm_radius(s_.comm_radius);
    v.t_min(t_min(g_, s_.agents.count, s_.motion.v_max));
    v.ended(r != nullptr);
    v.T(r ? r->T : 0.0);
    v.state().header(v.header());
    dds::world_state_msg(world_, g_, v.state());
    v.maps().resize(maps_.size());
    for (std::size_t a = 0; a < maps_.size(); ++a) {
      auto& bits = v.maps()[a].bits();
      if (answered_.size() > a && answered_[a])
        bits.assign(maps_[a].words().begin(), maps_[a].words().end());
      else
        bits.clear();
    }
    v.rejected(admission_.rejected().json());
    view_.send(v);
  }
  // network.pace: the episode's ticks kept to at most `pace` simulated seconds per second, the
  // world beating (its heartbeats, every 0.25 s) while it waits. Wall time only: no result
  // changes.
  void keep_pace() {
    if (!(s_.network.pace > 0)) return;
    const auto due = paced_from_ + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>((world_.tick() + 1) * s_.motion.dt / s_.network.pace));
    for (auto now = Clock::now(); now < due; now = Clock::now()) {
      std::this_thread::sleep_for(std::min<Clock::duration>(due - now, std::chrono::milliseconds(100)));
      hb_.beat(run_, episode_);
      publish_view(nullptr);
      bus_.check_stop();
    }
  }
  // Observers get the world's requests and the answers it takes inside its states (uavcov.idl's
  // Relayed), not as readers of their own.
  void relay_request(int agent, const msg::DecisionRequest& m) {
    const auto now = std::chrono::system_clock::now().time_since_epoch();
    const auto ns = static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(now).count());
    states_.filling().relay(dds::TopicId::Request, agent, &m, ns, ns);
  }
  bool observed_ = false;  // an observer has matched the world's states (as of the last tick)
  Clock::time_point state_sent_{};
  dds::Bus& bus_;
  dds::Admission& admission_;
  dds::Heartbeats& hb_;
  const Scenario& s_;
  const Grid& g_;
  World& world_;
  ProcessSchedule schedule_;
  std::vector<dds::Writer<dds::TopicId::Request>> req_;  // one per agent: each hears only its own requests
  std::vector<dds::Inbox<dds::TopicId::Decision>> dec_;  // one per agent
  dds::Writer<dds::TopicId::Report> report_;
  dds::Writer<dds::TopicId::WorldState> state_;
  StateSender states_;  // after state_, which it writes
  dds::Writer<dds::TopicId::WorldView> view_;
  msg::WorldView view_msg_;
  Clock::time_point view_sent_{};
  msg::RunMode mode_ = msg::MODE_UNTRAINED;
  Clock::time_point paced_from_{};  // the episode's start, for network.pace
  std::vector<char> answered_;  // per agent: has answered a request this episode (its map is its own)
  std::vector<CellSet> maps_;
  std::uint64_t run_ = 0;
  std::uint32_t episode_ = 0;
  int kill_tick_ = -1;
  Clock::time_point checked_{};
  // Where the episode's wall time goes (msg::WallProfile, uavcov bench --dds).
  struct Profile {
    Clock::time_point t0{};
    Clock::duration fanout{}, first{}, barrier{};
    long requests = 0, neighbours = 0, decision_ticks = 0;
    int last_tick = -1;
    double cpu0 = -1;  // proc::host_busy_seconds() at the start
  };
  Profile profile_;
  static double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }
};

}  // namespace

struct WorldProcess::Impl {
  Impl(const Scenario& sc, int d, const dds::Seams& seams)
      : s(sc), domain(d), bus(domain, s.network, "world", dds::participant_id_of(dds::kSenderWorld), seams),
        admission(s.agents.count), grid(s.area.width, s.area.height, s.sensing_radius), world(s, grid),
        follower(bus, admission, dds::kSenderWorld, dds::contract_of(s, "world", "")),
        hb(bus, admission, dds::kSenderWorld, s.network.deadline), fleet(bus, admission, hb, s, grid, world) {
    // Without DDS Security an outsider's refused sample ends the run (inbox.h).
    admission.set_strict(!s.network.security_enabled);
    bus.set_guard([this] { admission.check(); });
    follower.need(needed);
    fleet.need(needed);
  }
  int run();

  const Scenario& s;
  int domain;
  dds::Bus bus;
  dds::Admission admission;
  Grid grid;
  World world;
  dds::RunFollower follower;
  dds::Heartbeats hb;
  DdsFleet fleet;
  dds::MatchList needed;
  std::string out;  // write_episodes
};

int WorldProcess::Impl::run() {
  spdlog::info("on domain {}: waiting for {} agents and the coordinator", domain, s.agents.count);
  dds::WaitWatch discovery(s.network.discovery_timeout);
  bool matched_before = false, started = false;
  for (;;) {
    if (!started) bus.check_start(needed, dds::hang_seconds(s.agents.count));
    const bool matched_all = matched_before || bus.ready(needed);
    if (matched_all && !matched_before) spdlog::info("every agent and the coordinator matched: ready");
    matched_before = matched_before || matched_all;
    follower.announce(matched_all);
    const bool on = follower.poll([&](const dds::EpisodeStart& e) {
      if (!started) spdlog::info("run {:016x} started", follower.run());
      started = true;
      fleet.begin(follower.run(), e);
      EpisodeOptions opt;
      opt.episode = static_cast<int>(e.episode);
      opt.alive = e.alive;
      const bool files = !out.empty() && e.mode != EpisodeMode::Learning;
      opt.trajectory = opt.coverage_curve = opt.network = files;
      const EpisodeResult r = run_episode(s, grid, world, fleet, e.starts, opt);
      if (files) {
        const std::string dir = out + "/episode-" + std::to_string(e.episode);
        try {
          std::filesystem::create_directories(dir);
          nlohmann::json j = episode_json(r, grid);
          j["mode"] = mode_name(e.mode);
          j["source"] = "the world process of a fleet";
          j["scenario"] = scenario_json(s, "");
          write_episode_files(dir, r, s, j);
        } catch (const std::exception& ex) {
          spdlog::error("cannot write the files of episode {} to {}: {} (the run goes on)", e.episode, dir, ex.what());
        }
      }
      spdlog::debug("episode {}: T = {} s ({}), {} ticks, {} rounds, {} lost", e.episode, r.T,
                    r.covered ? "covered" : "time-out", r.ticks, r.rounds, r.lost_agents.size());
    });
    if (!on) {
      const dds::Rejections& rejected = admission.rejected();
      spdlog::info("run over after {} episodes{}", follower.next_episode(),
                   rejected.total() > 0 ? "; refused " + std::to_string(rejected.total()) + " samples: " + rejected.json() : "");
      if (bus.seams().events) bus.seams().events->run_over("world");
      return 0;
    }
    bus.check_stop();
    hb.beat(follower.run(), follower.next_episode());
    if (follower.run() != 0) {
      hb.check(dds::kSenderCoordinator, "waiting for episode " + std::to_string(follower.next_episode()));
    } else if (discovery.expired()) {
      throw dds::PeerSilent("no run started within network.discovery_timeout = " +
                                std::to_string(s.network.discovery_timeout) + " s",
                            "coordinator");
    }
    bus.wait(0.1);
  }
}

WorldProcess::WorldProcess(const Scenario& s, int domain, const dds::Seams& seams)
    : impl_(std::make_unique<Impl>(s, domain, seams)) {}
WorldProcess::~WorldProcess() = default;
int WorldProcess::run() { return impl_->run(); }
void WorldProcess::stop() { impl_->bus.stop(); }
void WorldProcess::write_episodes(const std::string& dir) { impl_->out = dir; }

}  // namespace uavcov::runtime
