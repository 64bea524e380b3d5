// `uavcov coordinator`: the episode lifecycle over DDS (coordinator_process.h).
#include <spdlog/spdlog.h>

#include <chrono>
#include <set>

#include "uavcov/coordinator/coordinator_process.h"
#include "uavcov/dds/follower.h"
#include "uavcov/eval.h"
#include "uavcov/report.h"
#include "uavcov/training.h"

namespace uavcov::runtime {
namespace {
using Clock = std::chrono::steady_clock;

std::string name_of(int sender) { return sender < 0 ? std::string("world") : "agent " + std::to_string(sender); }

class DdsRunner : public EpisodeRunner {
 public:
  DdsRunner(dds::Bus& bus, const Scenario& s, std::uint64_t run)
      : bus_(bus), hb_(bus, dds::kSenderCoordinator, s.network.deadline), s_(s),
        grid_(s.area.width, s.area.height, s.sensing_radius), run_(run) {
    control_ = bus.writer(dds::kTopicControl, dds::fdds::TypeSupport(new msg::EpisodeControlPubSubType()));
    reward_ = bus.writer(dds::kTopicReward, dds::fdds::TypeSupport(new msg::EpisodicRewardPubSubType()));
    report_ = bus.reader(dds::kTopicReport, dds::fdds::TypeSupport(new msg::EpisodeReportPubSubType()));
    status_ = bus.reader(dds::kTopicStatus, dds::fdds::TypeSupport(new msg::AgentStatusPubSubType()));
  }

  // Waits until the world and all N agents have announced themselves and every topic has
  // matched them: a late agent is waited for, up to network.discovery_timeout.
  void wait_for_everyone() {
    const int n = s_.agents.count;
    std::set<int> ready;
    dds::WaitWatch watch(s_.network.discovery_timeout);
    auto missing = [&] {
      std::string m;
      for (int i = -1; i < n; ++i)
        if (!ready.count(i)) m += (m.empty() ? "" : ", ") + name_of(i);
      return m;
    };
    for (;;) {
      dds::drain<msg::AgentStatus>(status_, [&](const msg::AgentStatus& st) {
        const int who = st.header().sender();
        if (st.kind() == msg::STATUS_READY && who >= -1 && who < n && ready.insert(who).second)
          spdlog::info("{} joined ({} of {})", name_of(who), ready.size(), n + 1);
      });
      const bool all = static_cast<int>(ready.size()) == n + 1 && dds::matched(control_) >= n + 1 &&
                       dds::matched(reward_) >= n && dds::matched(report_) >= 1 && dds::matched(status_) >= n + 1;
      if (all) return;
      bus_.check_stop();
      hb_.beat();
      watch.note([&] { return missing().empty() ? std::string("topic matching") : missing(); });
      if (watch.expired()) {
        const std::string who = missing();
        throw dds::PeerSilent("waited network.discovery_timeout = " + std::to_string(s_.network.discovery_timeout) +
                                  " s for: " + (who.empty() ? std::string("topic matching") : who),
                              who.empty() ? std::string("a process that joined but did not match") : who);
      }
      bus_.wait(0.05);
    }
  }

  EpisodeResult run(const std::vector<Vec2>& starts, EpisodeMode mode) override {
    const int n = s_.agents.count;
    msg::EpisodeControl c;
    c.header(dds::stamp(run_, episode_, -1, dds::kSenderCoordinator));
    c.command(msg::CONTROL_START);
    c.mode(dds::mode_msg(mode));
    std::vector<double> v;
    for (const Vec2& p : starts) v.insert(v.end(), {p.x(), p.y()});
    c.starts(v);
    control_->write(&c);

    // The world's report.
    EpisodeResult r;
    std::vector<std::vector<int>> nb;
    bool have = false;
    dds::WaitWatch watch(s_.network.deadline);
    while (!have) {
      hb_.beat(run_, episode_);
      dds::drain<msg::EpisodeReport>(report_, [&](const msg::EpisodeReport& m) {
        if (m.header().run() != run_ || m.header().episode() != episode_) return;
        r = dds::result_of(m, s_, grid_, starts, nb);
        have = true;
      });
      if (have) break;
      bus_.check_stop();
      // A long episode keeps the world busy: it is silent only when its heartbeat stops (it
      // gives up itself, naming the agent, when an agent stops answering).
      watch.note([&] { return "the world's report of episode " + std::to_string(episode_); });
      if (hb_.heard(dds::kSenderWorld))
        hb_.check(dds::kSenderWorld, "waiting for the report of episode " + std::to_string(episode_));
      else if (watch.expired())
        throw dds::PeerSilent("no heartbeat and no report from the world for episode " + std::to_string(episode_) +
                                  " within network.deadline",
                              "world");
      bus_.wait(0.05);
    }
    spdlog::debug("episode {}: T = {} s ({}), R = {}", episode_, r.T, r.covered ? "covered" : "time-out", r.R);
    // R(T) (4.7) to the whole team.
    msg::EpisodicReward w;
    w.header(dds::stamp(run_, episode_, r.ticks - 1, dds::kSenderCoordinator));
    w.R(r.R);
    w.T(r.T);
    w.ticks(r.ticks);
    w.final_neighbours(dds::neighbours_msg(nb));
    reward_->write(&w);
    q_checksums_.assign(static_cast<std::size_t>(n), 0);
    await_agents(msg::STATUS_LEARNED, "confirm the episodic reward of episode " + std::to_string(episode_),
                 [&](const msg::AgentStatus& st) {
                   q_checksums_[static_cast<std::size_t>(st.header().sender())] = st.q_checksum();
                 });
    ++episode_;
    total_ticks_ += r.ticks;
    return r;
  }

  // Every agent saves its table as of `learned` learning episodes into the checkpoint
  // folder it was started with; then the checkpoint is committed (training.json, last).
  void checkpoint(const std::string& dir, Algorithm algo, const std::vector<double>& history) {
    msg::EpisodeControl c;
    c.header(dds::stamp(run_, episode_, -1, dds::kSenderCoordinator));
    c.command(msg::CONTROL_CHECKPOINT);
    c.learned(history.size());
    control_->write(&c);
    await_agents(msg::STATUS_SAVED, "save the checkpoint of " + std::to_string(history.size()) + " episodes",
                 [&](const msg::AgentStatus& st) {
                   if (st.learned() != history.size())
                     throw dds::DdsError(name_of(st.header().sender()) + " saved a table of " +
                                         std::to_string(st.learned()) + " learning episodes, expected " +
                                         std::to_string(history.size()));
                 });
    commit_checkpoint(dir, algo, s_, history);
    spdlog::info("checkpoint of {} episodes committed in {}", history.size(), dir);
  }

  void finish() {
    msg::EpisodeControl c;
    c.header(dds::stamp(run_, episode_, -1, dds::kSenderCoordinator));
    c.command(msg::CONTROL_RUN_OVER);
    control_->write(&c);
    // Give the reliable writer a moment to deliver before the participant goes away.
    control_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
  }

  const Grid& grid() const { return grid_; }
  std::uint32_t episodes() const { return episode_; }
  long total_ticks() const { return total_ticks_; }
  const std::vector<std::uint64_t>& q_checksums() const { return q_checksums_; }

 private:
  // Waits for a status of `kind` about the current episode from every agent.
  void await_agents(msg::StatusKind kind, const std::string& what, const std::function<void(const msg::AgentStatus&)>& f) {
    const int n = s_.agents.count;
    std::set<int> done;
    // An agent's answer may wait on its neighbours' ξ answers: one second more than theirs.
    dds::WaitWatch watch(dds::Heartbeats::relay_deadline(s_.network.deadline));
    auto missing = [&] {
      std::string m;
      for (int i = 0; i < n; ++i)
        if (!done.count(i)) m += (m.empty() ? "" : ", ") + name_of(i);
      return m;
    };
    while (static_cast<int>(done.size()) < n) {
      dds::drain<msg::AgentStatus>(status_, [&](const msg::AgentStatus& st) {
        const auto& h = st.header();
        if (st.kind() != kind || h.run() != run_ || h.episode() != episode_ || h.sender() < 0 || h.sender() >= n) return;
        if (done.insert(h.sender()).second) f(st);
      });
      if (static_cast<int>(done.size()) == n) break;
      bus_.check_stop();
      hb_.beat(run_, episode_);
      watch.note([&] { return missing() + " to " + what; });
      if (watch.expired())
        throw dds::PeerSilent(missing() + " did not " + what + " within network.deadline + 1 = " +
                                  std::to_string(s_.network.deadline + 1) + " s",
                              missing());
      bus_.wait(0.05);
    }
  }

  dds::Bus& bus_;
  dds::Heartbeats hb_;
  const Scenario& s_;
  Grid grid_;
  std::uint64_t run_;
  std::uint32_t episode_ = 0;
  long total_ticks_ = 0;
  std::vector<std::uint64_t> q_checksums_;
  dds::fdds::DataWriter* control_;
  dds::fdds::DataWriter* reward_;
  dds::fdds::DataReader* report_;
  dds::fdds::DataReader* status_;
};

std::string hexs(const std::vector<std::uint64_t>& v) {
  std::string s;
  for (auto x : v) s += (s.empty() ? "" : ",") + hex64(x);
  return s;
}

}  // namespace

nlohmann::json run_coordinator(const Scenario& s, int domain, const CoordinatorJob& job) {
  dds::Bus bus(domain, s.network, "uavcov coordinator");
  const std::uint64_t run_id = dds::fresh_run_id();
  DdsRunner runner(bus, s, run_id);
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
    const EpisodeResult untrained = runner.run(starts, EpisodeMode::Untrained);
    TrainOptions opt;
    opt.max_episodes = job.train_episodes > 0 ? job.train_episodes : training_episodes(s, job.algo);
    opt.stop_unchanged = s.training.stop_unchanged;
    if (job.progress) opt.progress = [&](const TrainProgress& p) { job.progress(p, opt.max_episodes); };
    if (!job.save.empty()) {
      opt.checkpoint_every = s.training.checkpoint_every;
      opt.checkpoint = [&](int, const std::vector<double>& h) { runner.checkpoint(job.save, job.algo, h); };
    }
    const TrainResult r = train(runner, s, job.algo, starts, opt);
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
  if (!j.contains("ticks")) j["ticks"] = runner.total_ticks();
  return j;
}

}  // namespace uavcov::runtime
