// `uavcov coordinator`: the episode lifecycle over DDS. It waits for the world and every
// agent, starts each episode, turns the world's report into R(T) for the whole team,
// broadcasts it, waits until every agent has learned from it, and decides what comes next
// with the same train() the in-process commands use.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <set>

#include "runtime.h"
#include "uavcov/dds/convert.h"
#include "uavcov/eval.h"
#include "uavcov/report.h"
#include "uavcov/training.h"

namespace uavcov::runtime {
namespace {
using Clock = std::chrono::steady_clock;

class DdsRunner : public EpisodeRunner {
 public:
  DdsRunner(dds::Bus& bus, const Scenario& s, std::uint64_t run)
      : bus_(bus), s_(s), grid_(s.area.width, s.area.height, s.sensing_radius), run_(run) {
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
    const auto deadline = Clock::now() + std::chrono::duration<double>(s_.network.discovery_timeout);
    for (;;) {
      dds::drain<msg::AgentStatus>(status_, [&](const msg::AgentStatus& st) {
        if (st.header().episode() == dds::kReadyEpisode && st.header().sender() >= -1 && st.header().sender() < n)
          ready.insert(st.header().sender());
      });
      const bool all = static_cast<int>(ready.size()) == n + 1 && dds::matched(control_) >= n + 1 &&
                       dds::matched(reward_) >= n && dds::matched(report_) >= 1 && dds::matched(status_) >= n + 1;
      if (all) return;
      if (Clock::now() > deadline) {
        std::string missing;
        for (int i = -1; i < n; ++i)
          if (!ready.count(i)) missing += (missing.empty() ? "" : ", ") + (i < 0 ? std::string("world") : "agent " + std::to_string(i));
        throw dds::DdsError("waited network.discovery_timeout = " + std::to_string(s_.network.discovery_timeout) +
                            " s for: " + (missing.empty() ? std::string("topic matching") : missing));
      }
      bus_.wait(0.05);
    }
  }

  EpisodeResult run(const std::vector<Vec2>& starts, EpisodeMode mode) override {
    const int n = s_.agents.count;
    msg::EpisodeControl c;
    c.header(dds::stamp(run_, episode_, -1, dds::kSenderCoordinator));
    c.command(1);
    c.mode(static_cast<std::uint8_t>(mode));
    std::vector<double> v;
    for (const Vec2& p : starts) v.insert(v.end(), {p.x(), p.y()});
    c.starts(v);
    control_->write(&c);

    // The world's report.
    EpisodeResult r;
    std::vector<std::vector<int>> nb;
    bool have = false;
    auto deadline = Clock::now() + std::chrono::duration<double>(s_.network.deadline);
    while (!have) {
      dds::drain<msg::EpisodeReport>(report_, [&](const msg::EpisodeReport& m) {
        if (m.header().run() != run_ || m.header().episode() != episode_) return;
        r = dds::result_of(m, s_, grid_, starts, nb);
        have = true;
      });
      if (have) break;
      // Long episodes keep the world busy; it is alive while its decisions flow.
      if (Clock::now() > deadline)
        throw dds::DdsError("no episode report from the world for episode " + std::to_string(episode_) + " within " +
                            std::to_string(s_.network.deadline) + " s");
      bus_.wait(0.05);
    }
    // R(T) (4.7) to the whole team.
    msg::EpisodicReward w;
    w.header(dds::stamp(run_, episode_, r.ticks - 1, dds::kSenderCoordinator));
    w.R(r.R);
    w.T(r.T);
    w.ticks(r.ticks);
    w.final_neighbours(dds::neighbours_msg(nb));
    reward_->write(&w);
    std::set<int> done;
    deadline = Clock::now() + std::chrono::duration<double>(s_.network.deadline);
    q_checksums_.assign(static_cast<std::size_t>(n), 0);
    while (static_cast<int>(done.size()) < n) {
      dds::drain<msg::AgentStatus>(status_, [&](const msg::AgentStatus& st) {
        const auto& h = st.header();
        if (h.run() != run_ || h.episode() != episode_ || h.sender() < 0 || h.sender() >= n) return;
        done.insert(h.sender());
        q_checksums_[static_cast<std::size_t>(h.sender())] = st.q_checksum();
      });
      if (static_cast<int>(done.size()) == n) break;
      if (Clock::now() > deadline)
        throw dds::DdsError("only " + std::to_string(done.size()) + " of " + std::to_string(n) +
                            " agents confirmed the episodic reward of episode " + std::to_string(episode_));
      bus_.wait(0.05);
    }
    ++episode_;
    total_ticks_ += r.ticks;
    return r;
  }

  void finish() {
    msg::EpisodeControl c;
    c.header(dds::stamp(run_, episode_, -1, dds::kSenderCoordinator));
    c.command(2);
    c.mode(0);
    control_->write(&c);
    // Give the reliable writer a moment to deliver before the participant goes away.
    control_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
  }

  const Grid& grid() const { return grid_; }
  std::uint32_t episodes() const { return episode_; }
  long total_ticks() const { return total_ticks_; }
  const std::vector<std::uint64_t>& q_checksums() const { return q_checksums_; }

 private:
  dds::Bus& bus_;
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

int run_coordinator(const Scenario& s, int domain, const CoordinatorJob& job) {
  dds::Bus bus(domain, s.network, "uavcov coordinator");
  DdsRunner runner(bus, s, dds::fresh_run_id());
  const auto t0 = Clock::now();
  runner.wait_for_everyone();
  const double discovery_s = std::chrono::duration<double>(Clock::now() - t0).count();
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
    const TrainResult r = train(runner, s, job.algo, starts, opt);
    j = train_json(r, untrained.T, runner.grid());
    if (!job.save.empty()) {
      save_training_json(job.save, job.algo, s, r.history);
      j["saved"] = job.save;
    }
    j["q_checksums"] = hexs(runner.q_checksums());
  }
  const double wall = std::chrono::duration<double>(Clock::now() - t1).count();
  runner.finish();
  j["algo"] = algorithm_name(job.algo);
  j["transport"] = "dds";
  j["domain"] = domain;
  j["wall_s"] = wall;
  j["discovery_s"] = discovery_s;
  j["simulated_episodes"] = runner.episodes();
  j["simulated_ticks"] = runner.total_ticks();
  j["scenario"] = {{"file", job.scenario_file.empty() ? "<defaults>" : job.scenario_file},
                   {"hash", hex64(scenario_hash(s))}, {"seed", s.seed}, {"comm_radius", s.comm_radius}};
  if (!j.contains("ticks")) j["ticks"] = runner.total_ticks();
  if (job.json) {
    std::cout << j.dump() << std::endl;
  } else {
    std::printf("coordinator: %u episodes over DDS in %.2f s\n", runner.episodes(), wall);
  }
  return 0;
}

}  // namespace uavcov::runtime
