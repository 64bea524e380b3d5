// `uavcov coordinator`: the episode lifecycle over DDS (coordinator_process.h).
#include <spdlog/spdlog.h>

#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <set>
#include <thread>

#include "uavcov/coordinator/coordinator_process.h"
#include "uavcov/dds/follower.h"
#include "uavcov/dds/inbox.h"
#include "uavcov/dds/trust.h"
#include "uavcov/eval.h"
#include "uavcov/faults.h"
#include "uavcov/report.h"
#include "uavcov/training.h"

namespace uavcov::runtime {
namespace {
using Clock = std::chrono::steady_clock;

std::string name_of(int sender) { return sender < 0 ? std::string("world") : "agent " + std::to_string(sender); }

class DdsRunner : public EpisodeRunner {
 public:
  DdsRunner(dds::Bus& bus, const Scenario& s, std::uint64_t run, dds::Contract contract, int domain)
      : bus_(bus), admission_(s.agents.count), hb_(bus, admission_, dds::kSenderCoordinator, s.network.deadline), s_(s),
        grid_(s.area.width, s.area.height, s.sensing_radius), schedule_(s), run_(run), domain_(domain),
        contract_(std::move(contract)), alive_(static_cast<std::size_t>(s.agents.count), 1),
        ready_(static_cast<std::size_t>(s.agents.count), 0), t0_(Clock::now()), control_(bus), reward_(bus),
        report_(bus, -1, admission_) {
    // Without DDS Security an outsider's refused sample ends the run (inbox.h).
    admission_.set_strict(!s.network.security_enabled, false);
    bus_.set_guard([this] { admission_.check(); });
    // Joins: the coordinator binds their participants itself (take_joins).
    join_.emplace_back(bus, dds::kSenderWorld, admission_, dds::Bind::Role);
    for (int i = 0; i < s.agents.count; ++i) join_.emplace_back(bus, i, admission_, dds::Bind::Role);
    for (int i = 0; i < s.agents.count; ++i) status_.emplace_back(bus, i, admission_);
  }
  ~DdsRunner() override { bus_.set_guard({}); }
  DdsRunner(const DdsRunner&) = delete;
  DdsRunner& operator=(const DdsRunner&) = delete;

  // Waits until the world and all N agents have joined with a contract equal to ours and
  // every topic has matched them: a late agent is waited for, up to
  // network.discovery_timeout. A process with another contract, a second process claiming a
  // taken role, or another run on the domain ends this with ContractError (exit 2).
  void wait_for_everyone() {
    try {
      wait_for_joins();
    } catch (const dds::ContractError& e) {
      refuse(e.what());
      throw;
    }
  }

  // A fleet that cannot be one (another contract, a second claimant of a role): every
  // process that joined, and the one refused, are told why, and so is every process that
  // joins in the next 1.5 s, so that all of them end at once (exit 2) instead of waiting out
  // network.discovery_timeout.
  void refuse(const std::string& why) {
    if (refusing_.empty()) return;  // not a refusal of joins (another run on the domain)
    std::set<dds::Prefix> told;
    auto tell = [&](const std::vector<dds::Prefix>& whom) {
      msg::EpisodeControl c;
      c.header(dds::stamp(0, 0, -1, dds::kSenderCoordinator));
      c.command(msg::CONTROL_REFUSED);
      c.reason(why.substr(0, 1024));
      std::vector<std::uint8_t> bytes;
      for (const dds::Prefix& p : whom) bytes.insert(bytes.end(), p.begin(), p.end());
      c.participants(bytes);
      control_.send(c);
      told.insert(whom.begin(), whom.end());
    };
    // A process that joined has its control reader, but our writer may not have matched it
    // yet (the join's writer and reader match on their own): up to 5 s for that (under CI
    // load 1.5 s was once too little, and that agent waited out network.discovery_timeout).
    const auto matched_by = Clock::now() + std::chrono::seconds(5);
    while (control_.matched() < static_cast<int>(refusing_.size()) && Clock::now() < matched_by)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const auto until = Clock::now() + std::chrono::milliseconds(1500);
    tell(refusing_);
    while (Clock::now() < until) {
      std::vector<dds::Prefix> late;
      for (auto& inbox : join_)
        inbox.take([&](const msg::Join&, const dds::From& from) {
          if (!told.count(from.participant)) late.push_back(from.participant);
        });
      if (!late.empty()) {
        std::sort(late.begin(), late.end());
        late.erase(std::unique(late.begin(), late.end()), late.end());
        tell(late);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    control_.get()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(1, 0));
  }

  void wait_for_joins() {
    const int n = s_.agents.count;
    dds::WaitWatch watch(s_.network.discovery_timeout);
    auto missing = [&] {
      std::string m;
      if (!joined_ready_[static_cast<std::size_t>(dds::Members::world())]) m = "world";
      for (int i = 0; i < n; ++i)
        if (!joined_ready_[static_cast<std::size_t>(dds::Members::agent(i))]) m += (m.empty() ? "" : ", ") + name_of(i);
      return m;
    };
    // What is still missing, named: the roles not ready, then each topic short of its peers.
    auto pending = [&] {
      std::string m = missing();
      auto add = [&](const std::string& what) { m += (m.empty() ? "" : "; ") + what; };
      auto count = [&](const char* topic, int got, int want) {
        if (got < want) add(std::string(topic) + " matched " + std::to_string(got) + " of " + std::to_string(want));
      };
      // Readers: the world and the agents, and launch --record's observers (network.observers).
      count(dds::topic(dds::TopicId::Control).base, control_.matched(), n + 1 + s_.network.observers);
      count(dds::topic(dds::TopicId::Reward).base, reward_.matched(), n + s_.network.observers);
      count(dds::topic(dds::TopicId::Report).base, report_.matched(), 1);
      std::string st;
      for (int i = 0; i < n; ++i)
        if (status_[static_cast<std::size_t>(i)].matched() < 1) st += (st.empty() ? "" : ", ") + std::to_string(i);
      if (!st.empty()) add("the status topics of agents " + st + " not matched");
      return m.empty() ? std::string("everyone, for half a second") : m;
    };
    auto settled = Clock::now();
    auto said = Clock::now();
    // Another coordinator's heartbeat on this domain: a run is already here.
    for (;;) {
      take_joins(true);
      dds::Prefix other;
      if (hb_.other_coordinator(bus_.prefix(), other))
        throw dds::ContractError("domain " + std::to_string(domain_) + " already has a run: another coordinator (participant " +
                                 dds::show(other) + ") beats on it");
      bool statuses = true;
      for (const auto& r : status_) statuses = statuses && r.matched() >= 1;
      bool ready = true;
      for (int slot = 0; slot < n + 2; ++slot) ready = ready && (slot == dds::Members::coordinator() || joined_ready_[static_cast<std::size_t>(slot)]);
      // A second claimant of a role is settled before anything starts (take_joins).
      for (auto& [held, since] : claimant_)
        if (held != dds::Prefix{} && bus_.gone(held)) held = dds::Prefix{};
      for (const auto& c : claimant_) ready = ready && c.first == dds::Prefix{};
      const bool all = missing().empty() && ready && control_.matched() >= n + 1 + s_.network.observers &&
                       reward_.matched() >= n + s_.network.observers &&
                       report_.matched() >= 1 && statuses;
      // Everyone ready for half a second: time to hear another coordinator's heartbeat or a
      // second process claiming a role, before anything starts.
      if (!all) settled = Clock::now();
      if (all && Clock::now() - settled > std::chrono::milliseconds(500)) return;
      bus_.check_stop();
      hb_.beat();
      watch.note(pending);
      if (Clock::now() - said > std::chrono::seconds(5)) {
        said = Clock::now();
        spdlog::info("still waiting {:.1f} s for: {}", watch.elapsed(), pending());
      }
      if (watch.expired()) {
        const std::string who = missing();
        throw dds::PeerSilent("waited network.discovery_timeout = " + std::to_string(s_.network.discovery_timeout) +
                                  " s for: " + pending(),
                              who.empty() ? std::string("a process that joined but did not match") : who);
      }
      bus_.wait(0.05);
    }
  }

  // A resumed run: the world's and coordinator's scripted kills and the stalls happened in
  // the run it resumes and are not repeated (docs/faults.md); episodes continue from `next`.
  void resume_at(std::uint32_t next) {
    process_faults_ = false;
    episode_ = next;
  }
  // The learning episodes the run has had (a resumed run: its checkpoint's), told to the
  // agents with each start: a checkpoint names their tables by it.
  void set_learned(std::uint64_t n) { learned_ = n; }

  EpisodeResult run(const std::vector<Vec2>& starts, EpisodeMode mode) override {
    const int n = s_.agents.count;
    const int ep = static_cast<int>(episode_);
    if (process_faults_ && schedule_.role_kill_episode(FaultRole::Coordinator) == ep) {
      spdlog::warn("scripted kill (faults.processes): the coordinator ends itself before episode {}", ep);
      spdlog::default_logger()->flush();
      proc::note_place(ep, -1);
      proc::write_exit_record(128 + SIGKILL, "scripted-kill", "faults.processes kills the coordinator");
      ::raise(SIGKILL);
    }
    proc::note_place(ep, -1);
    take_part(ep);
    std::vector<std::int16_t> alive;
    for (int i = 0; i < n; ++i)
      if (alive_[static_cast<std::size_t>(i)]) alive.push_back(static_cast<std::int16_t>(i));
    if (alive.empty()) throw dds::DdsError("no agent is left to fly episode " + std::to_string(ep));
    msg::EpisodeControl c;
    c.header(dds::stamp(run_, episode_, -1, dds::kSenderCoordinator));
    c.command(msg::CONTROL_START);
    c.mode(dds::mode_msg(mode));
    std::vector<double> v;
    for (const Vec2& p : starts) v.insert(v.end(), {p.x(), p.y()});
    c.starts(v);
    c.alive(alive);
    c.process_faults(process_faults_);
    // The run and this coordinator's place in it, only now: until the run starts, every
    // coordinator's heartbeat is heard (another one on the domain: a run is on it).
    admission_.set_run(run_);
    admission_.bind(dds::Members::coordinator(), bus_.prefix());
    c.members(admission_.members().bytes());
    c.learned(learned_);
    control_.send(c);

    // The world's report.
    EpisodeResult r;
    std::vector<std::vector<int>> nb;
    bool have = false;
    dds::WaitWatch watch(s_.network.deadline);
    std::optional<dds::WaitWatch> moved_on;
    while (!have) {
      hb_.beat(run_, episode_);
      report_.take([&](const msg::EpisodeReport& m, const dds::From& from) {
        if (!from.bound) throw dds::BadSample("not the world of this run");
        if (have || m.header().episode() != episode_) return;
        r = dds::result_of(m, s_, grid_, starts, nb);
        world_rejected_ = m.rejected();
        if (!add_profile(m.profile(), m.ticks(), m.rounds()))
          report_.refuse(from, "its wall profile: a time that is negative, not finite or above 10^7 s, or a count out of range");
        have = true;
      });
      if (have) break;
      // Nothing is awaited from the agents during an episode: their joins (a restarted
      // agent's new process) and stray statuses are taken a few times a second, not at every
      // wake-up.
      if (Clock::now() - taken_ > std::chrono::milliseconds(100)) take_statuses();
      bus_.check_stop();
      // A long episode keeps the world busy: it is silent only when its heartbeat stops (it
      // loses an agent itself when the agent stops answering).
      watch.note([&] { return "the world's report of episode " + std::to_string(episode_); });
      // A report lost on the way (the world has moved on to the next episode) is an error
      // named as such, not a wait that never ends.
      if (hb_.world_past(run_, episode_)) {
        if (!moved_on) moved_on.emplace(dds::Heartbeats::direct_deadline(s_.network.deadline));
        if (moved_on->expired())
          throw dds::DdsError("the world finished episode " + std::to_string(episode_) +
                              " (its heartbeat says it waits for the next) but its report did not arrive within "
                              "network.deadline: lost in transport");
      }
      if (hb_.heard(dds::kSenderWorld))
        hb_.check(dds::kSenderWorld, "waiting for the report of episode " + std::to_string(episode_));
      else if (watch.expired())
        throw dds::PeerSilent("no heartbeat and no report from the world for episode " + std::to_string(episode_) +
                                  " within network.deadline",
                              "world");
      bus_.wait(0.05);
    }
    for (const LostAgent& l : r.lost_agents) lost(l);
    spdlog::debug("episode {}: T = {} s ({}), R = {}", episode_, r.T, r.covered ? "covered" : "time-out", r.R);
    // R(T) (4.7) to the whole team; those alive at the end learn.
    std::vector<std::int16_t> learners;
    for (int i = 0; i < n; ++i)
      if (alive_[static_cast<std::size_t>(i)]) learners.push_back(static_cast<std::int16_t>(i));
    if (static_cast<int>(learners.size()) != n) {
      r.alive_at_end = alive_;
    }
    msg::EpisodicReward w;
    w.header(dds::stamp(run_, episode_, r.ticks - 1, dds::kSenderCoordinator));
    w.R(r.R);
    w.T(r.T);
    w.ticks(r.ticks);
    w.final_neighbours(dds::neighbours_msg(nb));
    w.learners(learners);
    reward_.send(w);
    q_checksums_.assign(static_cast<std::size_t>(n), 0);
    await_agents(msg::STATUS_LEARNED, "confirm the episodic reward of episode " + std::to_string(episode_),
                 [&](const msg::AgentStatus& st) {
                   q_checksums_[static_cast<std::size_t>(st.header().sender())] = st.q_checksum();
                   agent_rejected_[static_cast<std::size_t>(st.header().sender())] = st.rejected();
                 });
    ++episode_;
    learned_ += mode == EpisodeMode::Learning;
    total_ticks_ += r.ticks;
    return r;
  }

  // Every agent saves its table as of `learned` learning episodes into the checkpoint
  // folder it was started with; then the checkpoint is committed (training.json, last).
  void checkpoint(const std::string& dir, Algorithm algo, const std::vector<double>& history) {
    for (int i = 0; i < s_.agents.count; ++i)
      if (!alive_[static_cast<std::size_t>(i)]) {
        spdlog::warn("checkpoint of {} episodes skipped: agent {} is lost, its table went with it", history.size(), i);
        return;
      }
    msg::EpisodeControl c;
    c.header(dds::stamp(run_, episode_, -1, dds::kSenderCoordinator));
    c.command(msg::CONTROL_CHECKPOINT);
    c.learned(history.size());
    control_.send(c);
    await_agents(msg::STATUS_SAVED, "save the checkpoint of " + std::to_string(history.size()) + " episodes",
                 [&](const msg::AgentStatus& st) {
                   if (st.learned() != history.size())
                     throw dds::DdsError(name_of(st.header().sender()) + " saved a table of " +
                                         std::to_string(st.learned()) + " learning episodes, expected " +
                                         std::to_string(history.size()));
                 });
    for (int i = 0; i < s_.agents.count; ++i)
      if (!alive_[static_cast<std::size_t>(i)]) {
        spdlog::warn("checkpoint of {} episodes not committed: agent {} was lost while saving", history.size(), i);
        return;
      }
    commit_checkpoint(dir, algo, s_, history);
    spdlog::info("checkpoint of {} episodes committed in {}", history.size(), dir);
  }

  void finish() {
    msg::EpisodeControl c;
    c.header(dds::stamp(run_, episode_, -1, dds::kSenderCoordinator));
    c.command(msg::CONTROL_RUN_OVER);
    control_.send(c);
    // Give the reliable writer a moment to deliver before the participant goes away.
    control_.get()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
  }

  const Grid& grid() const { return grid_; }
  std::uint32_t episodes() const { return episode_; }
  long total_ticks() const { return total_ticks_; }
  const std::vector<std::uint64_t>& q_checksums() const { return q_checksums_; }
  // Every UAV lost during the run, with the wall time the coordinator learnt of it.
  const nlohmann::json& lost_log() const { return lost_log_; }
  // Where the world's wall time went, over every episode of the run (msg::WallProfile):
  // per round and per simulated tick, in µs. Wall time: not part of any result.
  nlohmann::json wall_profile() const { return all_.json(); }
  // The same over the episodes after the run's first, its warm-up (the first episodes after
  // discovery run slower: 2 episodes of 30 agents cost 20 % more per tick than 128); null
  // with one episode.
  nlohmann::json wall_profile_warm() const { return warm_.episodes > 0 ? warm_.json() : nlohmann::json(); }
  // Every sample refused by this coordinator, the world and the agents (their last word).
  nlohmann::json rejected() const {
    std::map<std::string, long> all = admission_.rejected().counts();
    dds::merge_rejections(world_rejected_, all);
    for (const auto& a : agent_rejected_) dds::merge_rejections(a, all);
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [k, v] : all) j[k] = v;
    return j;
  }

 private:
  // Only a profile of finite, non-negative figures counts; a bad one is refused as a whole
  // (false), the episode's result is kept.
  bool add_profile(const msg::WallProfile& p, long ticks, long rounds) {
    for (double x : {p.episode(), p.fanout(), p.first(), p.barrier()})
      if (!std::isfinite(x) || x < 0 || x > 1e7) return false;
    if (p.requests() < 0 || p.decision_ticks() < 0 || p.decision_ticks() > ticks) return false;
    if (p.neighbours() < 0 || p.neighbours() > static_cast<std::int64_t>(p.requests()) * (s_.agents.count - 1)) return false;
    if (all_.episodes > 0) warm_.add(p, ticks, rounds);
    all_.add(p, ticks, rounds);
    return true;
  }
  void lost(const LostAgent& l) {
    if (!alive_[static_cast<std::size_t>(l.agent)]) return;
    alive_[static_cast<std::size_t>(l.agent)] = 0;
    ready_[static_cast<std::size_t>(l.agent)] = 0;
    const double wall = std::chrono::duration<double>(Clock::now() - t0_).count();
    spdlog::warn("agent {} lost in episode {} at tick {} ({})", l.agent, l.episode, l.tick, loss_cause_name(l.cause));
    lost_log_.push_back({{"agent", l.agent}, {"episode", l.episode}, {"tick", l.tick}, {"cause", loss_cause_name(l.cause)},
                         {"wall_s", wall}});
  }

  // Joins: before the run (`starting`) every contract is checked and the first process of
  // each role is bound to it; a mismatch or a second claimant ends the start-up
  // (ContractError). During the run a join is a lost agent's new process (a restart): it is
  // checked and bound again; any other is refused and counted.
  void take_joins(bool starting) {
    const int n = s_.agents.count;
    // Before the run, a process that left is forgotten: a new one may take its role (one
    // whose DDS Security handshake hung starts again, Bus::check_start).
    for (const dds::Prefix& p : bus_.take_removed())
      for (int slot = 0; starting && slot < n + 2; ++slot)
        if (slot != dds::Members::coordinator() && admission_.is(slot, p)) {
          spdlog::info("{} (participant {}) left before the run", slot == dds::Members::world() ? std::string("world")
                                                                                                   : name_of(slot - 2),
                       dds::show(p));
          admission_.bind(slot, dds::Prefix{});
          joined_ready_[static_cast<std::size_t>(slot)] = 0;
        }
    for (auto& inbox : join_)
      inbox.take([&](const msg::Join& j, const dds::From& from) {
        // The admission checked the claim: the sender is the role of this join topic.
        const int who = j.header().sender();
        const std::string name = (who == dds::kSenderWorld ? std::string("world") : "agent " + std::to_string(who)) +
                                 " (pid " + std::to_string(j.pid()) + " on " + j.host().to_string() + ", participant " +
                                 dds::show(from.participant) + ")";
        const int slot = dds::Admission::slot_of(who);
        if (admission_.is(slot, from.participant)) {  // its repeats: readiness
          joined_ready_[static_cast<std::size_t>(slot)] = j.ready();
          if (!starting && who >= 0 && j.ready() && !alive_[static_cast<std::size_t>(who)]) ready_[static_cast<std::size_t>(who)] = 1;
          return;
        }
        const std::string bad = dds::contract_mismatch(contract_, dds::contract_of(j), name);
        if (admission_.bound(slot) && (starting || who < 0 || alive_[static_cast<std::size_t>(who)])) {
          const std::string why = "two processes claim " + (who < 0 ? std::string("the world") : "agent " + std::to_string(who)) +
                                  ": participant " + dds::show(admission_.at(slot)) + " first, then " + name;
          // Before the run a role's process may start again with a new participant
          // (Bus::check_start): its old one is gone within its lease (network.liveliness),
          // and then forgotten above. A second claimant is held that long, never bound on
          // what it says of itself (its pid and host can be copied); if the first is still
          // there, the fleet is refused, naming both.
          if (starting) {
            auto& [held, since] = claimant_[static_cast<std::size_t>(slot)];
            const auto now = Clock::now();
            if (held != from.participant) {
              held = from.participant;
              since = now;
            }
            if (now - since < std::chrono::duration<double>(s_.network.liveliness + 1.5)) return;
            refuse_joined(from.participant, why + " (both still there after " +
                                                std::to_string(s_.network.liveliness + 1.5).substr(0, 3) + " s)");
          }
          inbox.refuse(from, name, "its role is taken");
          return;
        }
        if (!bad.empty()) {
          if (starting) refuse_joined(from.participant, bad);
          inbox.refuse(from, name, bad);
          return;
        }
        admission_.bind(slot, from.participant);
        claimant_[static_cast<std::size_t>(slot)].first = dds::Prefix{};
        pid_[static_cast<std::size_t>(slot)] = j.pid();
        host_[static_cast<std::size_t>(slot)] = j.host().to_string();
        joined_ready_[static_cast<std::size_t>(slot)] = j.ready();
        if (starting) {
          spdlog::info("{} joined", name);
        } else {
          if (restart_ahead(who, static_cast<int>(episode_)))
            spdlog::info("agent {} is back (a new process, {}): it rejoins at its scripted restart once ready", who, name);
          else
            spdlog::info("agent {} is back (a new process, {}): it rejoins at the next episode once ready", who, name);
          if (j.ready()) ready_[static_cast<std::size_t>(who)] = 1;
        }
      });
  }

  // Before the run: the fleet is refused because of the join of `culprit`: every bound member
  // and the culprit are told (refuse()), then ContractError ends this coordinator.
  [[noreturn]] void refuse_joined(const dds::Prefix& culprit, const std::string& why) {
    refusing_.clear();
    for (int slot = 0; slot < s_.agents.count + 2; ++slot)
      if (slot != dds::Members::coordinator() && admission_.bound(slot)) refusing_.push_back(admission_.at(slot));
    refusing_.push_back(culprit);
    if (admission_.strict())
      throw dds::ContractError(why + "; without DDS Security (security.enabled: false) anyone on the domain can claim a role");
    throw dds::ContractError(why);
  }

  // Status samples of agent i: only its participant's count (the admission refuses others).
  void take_statuses(const std::function<void(const msg::AgentStatus&)>& current = {}) {
    taken_ = Clock::now();
    // A restarted agent's new process announces its join every 200 ms: taken at most every
    // 100 ms, not at each status.
    if (taken_ - joins_taken_ > std::chrono::milliseconds(100)) {
      joins_taken_ = taken_;
      take_joins(false);
    }
    for (int i = 0; i < s_.agents.count; ++i)
      status_[static_cast<std::size_t>(i)].take([&](const msg::AgentStatus& st, const dds::From& from) {
        if (!from.bound) throw dds::BadSample("not agent " + std::to_string(i) + " of this run");
        dds::check_status(st);
        if (current) current(st);
      });
  }

  // The fault script brings agent i back at an episode after `ep` (its new process waits for it).
  bool restart_ahead(int i, int ep) const { return schedule_.any_restart(i) && !schedule_.alive_at_start(i, ep); }

  // Who flies episode `ep`: the living, and the lost whose new process has announced itself
  // (a scripted restart is waited for, up to network.discovery_timeout).
  void take_part(int ep) {
    take_statuses();
    for (int i = 0; i < s_.agents.count; ++i) {
      if (alive_[static_cast<std::size_t>(i)]) continue;
      // A scripted restart brings its new process back at the episode the script names, as
      // in-process, even when it is ready earlier (launch starts it at once after the kill).
      if (restart_ahead(i, ep)) continue;
      if (schedule_.restarts_at(i, ep)) {
        dds::WaitWatch watch(s_.network.discovery_timeout);
        while (!ready_[static_cast<std::size_t>(i)]) {
          take_statuses();
          bus_.check_stop();
          hb_.beat(run_, episode_);
          watch.note([&] { return "agent " + std::to_string(i) + "'s new process (restart at episode " + std::to_string(ep) + ")"; });
          if (watch.expired())
            throw dds::PeerSilent("agent " + std::to_string(i) + " was to restart at episode " + std::to_string(ep) +
                                      " and did not join within network.discovery_timeout",
                                  "agent " + std::to_string(i));
          bus_.wait(0.05);
        }
      }
      if (ready_[static_cast<std::size_t>(i)]) {
        spdlog::info("agent {} rejoins at episode {}", i, ep);
        alive_[static_cast<std::size_t>(i)] = 1;
        ready_[static_cast<std::size_t>(i)] = 0;
      }
    }
  }

  // Waits for a status of `kind` about the current episode from every living agent; one
  // that does not answer in time is lost.
  void await_agents(msg::StatusKind kind, const std::string& what, const std::function<void(const msg::AgentStatus&)>& f) {
    const int n = s_.agents.count;
    std::set<int> done;
    // An agent's answer may wait on its neighbours' ξ answers: one second more than theirs.
    dds::WaitWatch watch(dds::Heartbeats::relay_deadline(s_.network.deadline));
    auto pending = [&] {
      std::vector<int> ids;
      for (int i = 0; i < n; ++i)
        if (alive_[static_cast<std::size_t>(i)] && !done.count(i)) ids.push_back(i);
      return ids;
    };
    auto names = [&] {
      std::string m;
      for (int i : pending()) m += (m.empty() ? "" : ", ") + name_of(i);
      return m;
    };
    while (!pending().empty()) {
      take_statuses([&](const msg::AgentStatus& st) {
        const auto& h = st.header();
        if (st.kind() != kind || h.run() != run_ || h.episode() != episode_) return;
        if (alive_[static_cast<std::size_t>(h.sender())] && done.insert(h.sender()).second) f(st);
      });
      if (pending().empty()) break;
      // An agent that died between episodes: its participant's lease lapsed
      // (network.liveliness), as the world sees a death during an episode.
      for (int i : pending())
        if (bus_.gone(admission_.at(dds::Members::agent(i)))) {
          spdlog::warn("agent {} is gone (its participant's lease lapsed) while the coordinator waited for it to {}", i,
                       what);
          lost(LostAgent{i, static_cast<int>(episode_), -1, LossCause::Died});
        }
      if (pending().empty()) break;
      bus_.check_stop();
      hb_.beat(run_, episode_);
      watch.note([&] { return names() + " to " + what; });
      if (watch.expired()) {
        for (int i : pending()) {
          spdlog::warn("agent {} did not {} within network.deadline + 1 s", i, what);
          lost(LostAgent{i, static_cast<int>(episode_), -1, LossCause::Silent});
        }
        break;
      }
      bus_.wait(0.05);
    }
  }

  dds::Bus& bus_;
  dds::Admission admission_;
  dds::Heartbeats hb_;
  const Scenario& s_;
  Grid grid_;
  ProcessSchedule schedule_;
  std::uint64_t run_;
  std::uint32_t episode_ = 0;
  bool process_faults_ = true;
  int domain_;
  dds::Contract contract_;
  std::string world_rejected_;
  std::vector<std::string> agent_rejected_ = std::vector<std::string>(static_cast<std::size_t>(s_.agents.count));
  long total_ticks_ = 0;
  std::uint64_t learned_ = 0;
  std::vector<std::uint64_t> q_checksums_;
  std::vector<char> alive_, ready_;
  std::vector<char> joined_ready_ = std::vector<char>(static_cast<std::size_t>(s_.agents.count) + 2, 0);
  nlohmann::json lost_log_ = nlohmann::json::array();
  // Sums of the episodes' wall profiles, checked by add_profile().
  struct Profile {
    msg::WallProfile p;
    long episodes = 0, ticks = 0, rounds = 0;
    std::int64_t requests = 0, neighbours = 0;  // summed here: a long run's would overflow the sample's 32 bits
    void add(const msg::WallProfile& e, long t, long r) {
      p.episode(p.episode() + e.episode());
      p.fanout(p.fanout() + e.fanout());
      p.first(p.first() + e.first());
      p.barrier(p.barrier() + e.barrier());
      requests += e.requests();
      neighbours += e.neighbours();
      p.decision_ticks(p.decision_ticks() + e.decision_ticks());
      // The host's CPU time counts only while every episode's is known.
      p.host_cpu(p.host_cpu() < 0 || e.host_cpu() < 0 || !std::isfinite(e.host_cpu()) ? -1.0 : p.host_cpu() + e.host_cpu());
      ++episodes;
      ticks += t;
      rounds += r;
    }
    nlohmann::json json() const {
      const double n = static_cast<double>(std::max<long>(1, rounds)), t = static_cast<double>(std::max<long>(1, ticks));
      const double rounds_s = p.fanout() + p.first() + p.barrier();
      return {{"episodes", episodes},
              {"episodes_s", p.episode()},
              {"rounds", rounds},
              {"ticks", ticks},
              {"requests_per_round", static_cast<double>(requests) / n},
              {"neighbours_per_request", static_cast<double>(neighbours) / static_cast<double>(std::max<std::int64_t>(1, requests))},
              {"decision_ticks_per_tick", static_cast<double>(p.decision_ticks()) / t},
              {"rounds_per_tick", static_cast<double>(rounds) / t},
              {"us_per_round", {{"fanout", p.fanout() * 1e6 / n},
                                {"first_decision", p.first() * 1e6 / n},
                                {"barrier", p.barrier() * 1e6 / n},
                                {"between_rounds", (p.episode() - rounds_s) * 1e6 / n}}},
              {"us_per_tick", p.episode() * 1e6 / t},
              // The whole host's busy CPU time (every process on it, all cores) while the episodes ran.
              {"host_cpu_us_per_round", p.host_cpu() < 0 ? nlohmann::json() : nlohmann::json(p.host_cpu() * 1e6 / n)},
              {"host_cores_busy", p.host_cpu() < 0 || p.episode() <= 0 ? nlohmann::json() : nlohmann::json(p.host_cpu() / p.episode())}};
    }
  };
  Profile all_, warm_;
  Clock::time_point t0_;
  Clock::time_point taken_{}, joins_taken_{};
  std::vector<dds::Prefix> refusing_;  // the participants a refusal of the fleet is addressed to  // the last take_statuses() and take_joins() during the run
  dds::Writer<dds::TopicId::Control> control_;
  dds::Writer<dds::TopicId::Reward> reward_;
  dds::Inbox<dds::TopicId::Report> report_;
  std::vector<dds::Inbox<dds::TopicId::Join>> join_;  // world, then agent i at 1 + i
  std::vector<std::uint32_t> pid_ = std::vector<std::uint32_t>(static_cast<std::size_t>(s_.agents.count) + 2, 0);  // by slot
  std::vector<std::string> host_ = std::vector<std::string>(static_cast<std::size_t>(s_.agents.count) + 2);
  // Before the run, per slot: a second participant claiming a bound role, since when.
  std::vector<std::pair<dds::Prefix, Clock::time_point>> claimant_ =
      std::vector<std::pair<dds::Prefix, Clock::time_point>>(static_cast<std::size_t>(s_.agents.count) + 2);
  std::vector<dds::Inbox<dds::TopicId::Status>> status_;  // one per agent
};

std::string hexs(const std::vector<std::uint64_t>& v) {
  std::string s;
  for (auto x : v) s += (s.empty() ? "" : ",") + hex64(x);
  return s;
}

}  // namespace

struct CoordinatorProcess::Impl {
  Impl(const Scenario& sc, int d, CoordinatorJob j, const dds::Seams& seams)
      : s(sc), domain(d), job(std::move(j)),
        bus(domain, s.network, "coordinator", dds::participant_id_of(dds::kSenderCoordinator), seams), run_id(dds::fresh_run_id()),
        runner(bus, s, run_id, dds::contract_of(s, "coordinator", algorithm_name(job.algo)), domain) {}
  nlohmann::json run();
  const Scenario& s;
  int domain;
  CoordinatorJob job;
  dds::Bus bus;
  std::uint64_t run_id;
  DdsRunner runner;
};

CoordinatorProcess::CoordinatorProcess(const Scenario& s, int domain, CoordinatorJob job, const dds::Seams& seams)
    : impl_(std::make_unique<Impl>(s, domain, std::move(job), seams)) {}
CoordinatorProcess::~CoordinatorProcess() = default;
nlohmann::json CoordinatorProcess::run() { return impl_->run(); }
void CoordinatorProcess::stop() { impl_->bus.stop(); }

nlohmann::json CoordinatorProcess::Impl::run() {
  spdlog::info("on domain {}: waiting for the world and {} agents", domain, s.agents.count);
  const auto t0 = Clock::now();
  runner.wait_for_everyone();
  const double discovery_s = std::chrono::duration<double>(Clock::now() - t0).count();
  spdlog::info("everyone joined in {:.2f} s; run {:016x} starts", discovery_s, run_id);
  const auto t1 = Clock::now();
  nlohmann::json j;
  if (!job.train) {
    std::vector<EpisodeResult> runs;
    for (int k = 0; k < job.episodes; ++k)
      runs.push_back(runner.run(initial_positions(s, s.seed, static_cast<std::uint64_t>(k)), EpisodeMode::Untrained));
    if (job.episodes == 1) {
      j = episode_json(runs.front(), runner.grid());
    } else {
      j = eval_json(summarize(std::move(runs)));
    }
  } else {
    const auto starts = initial_positions(s, s.seed, job.init);
    std::vector<double> history;
    if (!job.resume.empty()) history = read_checkpoint(job.resume, job.algo, s).history;
    runner.set_learned(history.size());
    const EpisodeResult untrained = runner.run(starts, EpisodeMode::Untrained);
    if (!job.resume.empty()) {
      runner.resume_at(static_cast<std::uint32_t>(history.size()) + 1);
      spdlog::info("resuming the checkpoint of {} episodes in {}", history.size(), job.resume);
    }
    TrainOptions opt;
    opt.max_episodes = job.train_episodes > 0 ? job.train_episodes : training_episodes(s, job.algo);
    opt.stop_unchanged = s.training.stop_unchanged;
    opt.untrained = &untrained;
    if (job.progress) opt.progress = [&](const TrainProgress& p) { job.progress(p, opt.max_episodes); };
    if (!job.save.empty()) {
      opt.checkpoint_every = s.training.checkpoint_every;
      opt.checkpoint = [&](int, const std::vector<double>& h) { runner.checkpoint(job.save, job.algo, h); };
    }
    const TrainResult r = train(runner, s, job.algo, starts, opt, history);
    j = train_json(r, untrained.T, runner.grid());
    if (!job.save.empty()) {
      runner.checkpoint(job.save, job.algo, r.history);
      j["saved"] = job.save;
    }
    j["q_checksums"] = hexs(runner.q_checksums());
  }
  const double wall = std::chrono::duration<double>(Clock::now() - t1).count();
  runner.finish();
  spdlog::info("run over: {} episodes in {:.2f} s", runner.episodes(), wall);
  j["algo"] = algorithm_name(job.algo);
  j["transport"] = "dds";
  j["domain"] = domain;
  j["wall_s"] = wall;
  j["discovery_s"] = discovery_s;
  j["simulated_episodes"] = runner.episodes();
  j["simulated_ticks"] = runner.total_ticks();
  j["scenario"] = scenario_json(s, job.scenario_file);
  j["faults"] = faults_json(s);
  j["lost_agents_detected"] = runner.lost_log();
  j["wall_profile"] = runner.wall_profile();
  if (const auto w = runner.wall_profile_warm(); !w.is_null()) j["wall_profile_warm"] = w;
  j["rejected"] = runner.rejected();
  if (!j.contains("ticks")) j["ticks"] = runner.total_ticks();
  return j;
}

}  // namespace uavcov::runtime
