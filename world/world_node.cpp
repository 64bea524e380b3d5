// `uavcov world`: the World of common/ driven over DDS. It owns simulated time and asks the
// agent processes only at ticks where some agent must decide (lookahead), and waits for
// exactly those answers before simulating on.
#include <spdlog/spdlog.h>

#include "uavcov/dds/follower.h"
#include "uavcov/engine.h"
#include "uavcov/world.h"
#include "uavcov/world/world_process.h"

namespace uavcov::runtime {
namespace {

std::string agent_list(const std::vector<int>& ids) {
  std::string s;
  for (int i : ids) s += (s.empty() ? "" : ", ") + std::to_string(i);
  return s;
}

class DdsFleet : public Fleet {
 public:
  DdsFleet(dds::Bus& bus, dds::Heartbeats& hb, const Scenario& s, const Grid& g, std::vector<dds::fdds::DataWriter*> req,
           dds::fdds::DataReader* dec, dds::fdds::DataWriter* report)
      : bus_(bus), hb_(hb), s_(s), g_(g), req_(std::move(req)), dec_(dec), report_(report),
        maps_(static_cast<std::size_t>(s.agents.count), CellSet(g.cells())) {}

  void begin(std::uint64_t run, std::uint32_t episode) {
    run_ = run;
    episode_ = episode;
  }
  void start(const World&) override {}

  void decide(const std::vector<DecisionTask>& tasks, std::vector<Decision>& decisions,
              std::vector<const CellSet*>& maps) override {
    const int tick = tasks.front().request.tick, round = tasks.front().request.round;
    std::vector<int> slot(static_cast<std::size_t>(s_.agents.count), -1);
    for (std::size_t k = 0; k < tasks.size(); ++k) {
      msg::DecisionRequest m;
      m.header(dds::stamp(run_, episode_, tick, dds::kSenderWorld));
      dds::request_msg(tasks[k], m);
      req_[static_cast<std::size_t>(tasks[k].agent)]->write(&m);
      slot[static_cast<std::size_t>(tasks[k].agent)] = static_cast<int>(k);
    }
    decisions.assign(tasks.size(), Decision{});
    maps.assign(tasks.size(), nullptr);
    std::size_t got = 0;
    auto missing = [&] {
      std::vector<int> ids;
      for (std::size_t k = 0; k < tasks.size(); ++k)
        if (!maps[k]) ids.push_back(tasks[k].agent);
      return ids;
    };
    // An agent's answer may wait on its neighbours' ξ answers: one second more than theirs.
    dds::WaitWatch watch(dds::Heartbeats::relay_deadline(s_.network.deadline));
    while (got < tasks.size()) {
      dds::drain<msg::GammaDecision>(dec_, [&](const msg::GammaDecision& d) {
        const auto& h = d.header();
        if (h.run() != run_ || h.episode() != episode_ || h.tick() != tick || d.round() != round) return;  // stale
        if (h.sender() < 0 || h.sender() >= s_.agents.count || slot[static_cast<std::size_t>(h.sender())] < 0)
          throw dds::DdsError("γ decision from agent " + std::to_string(h.sender()) + " that was not asked at tick " +
                              std::to_string(tick));
        const auto k = static_cast<std::size_t>(slot[static_cast<std::size_t>(h.sender())]);
        if (maps[k] != nullptr) return;  // a duplicate
        CellSet& buf = maps_[static_cast<std::size_t>(h.sender())];
        decisions[k] = dds::decision_of(d, g_, buf);
        maps[k] = &buf;
        ++got;
      });
      if (got == tasks.size()) break;
      bus_.check_stop();
      hb_.beat(run_, episode_, tick);
      watch.note([&] {
        return "agent(s) " + agent_list(missing()) + " to decide (episode " + std::to_string(episode_) + " tick " +
               std::to_string(tick) + ")";
      });
      if (watch.expired()) {
        const auto ids = missing();
        std::string who;
        for (int i : ids) who += (who.empty() ? "" : ", ") + ("agent " + std::to_string(i));
        throw dds::PeerSilent("agent(s) " + agent_list(ids) + " did not answer the decision request of episode " +
                                  std::to_string(episode_) + " tick " + std::to_string(tick) +
                                  " within network.deadline + 1 = " + std::to_string(s_.network.deadline + 1) + " s",
                              who);
      }
      bus_.wait(0.05);
    }
  }
  void end_tick() override { hb_.beat(run_, episode_); }
  void finish(const EpisodeResult& r, const World& w) override {
    msg::EpisodeReport m;
    m.header(dds::stamp(run_, episode_, r.ticks - 1, dds::kSenderWorld));
    dds::report_msg(r, w, m);
    report_->write(&m);
  }

 private:
  dds::Bus& bus_;
  dds::Heartbeats& hb_;
  const Scenario& s_;
  const Grid& g_;
  std::vector<dds::fdds::DataWriter*> req_;  // one per agent: each hears only its own requests
  dds::fdds::DataReader* dec_;
  dds::fdds::DataWriter* report_;
  std::vector<CellSet> maps_;
  std::uint64_t run_ = 0;
  std::uint32_t episode_ = 0;
};

}  // namespace

int run_world(const Scenario& s, int domain) {
  dds::Bus bus(domain, s.network, "uavcov world");
  auto* control = bus.reader(dds::kTopicControl, dds::fdds::TypeSupport(new msg::EpisodeControlPubSubType()));
  auto* decisions = bus.reader(dds::kTopicDecision, dds::fdds::TypeSupport(new msg::GammaDecisionPubSubType()));
  std::vector<dds::fdds::DataWriter*> requests;
  for (int i = 0; i < s.agents.count; ++i)
    requests.push_back(bus.writer(dds::request_topic(i), dds::fdds::TypeSupport(new msg::DecisionRequestPubSubType())));
  auto* reports = bus.writer(dds::kTopicReport, dds::fdds::TypeSupport(new msg::EpisodeReportPubSubType()));
  auto* status = bus.writer(dds::kTopicStatus, dds::fdds::TypeSupport(new msg::AgentStatusPubSubType()));
  spdlog::info("on domain {}: waiting for {} agents and the coordinator", domain, s.agents.count);

  const Grid grid(s.area.width, s.area.height, s.sensing_radius);
  World world(s, grid);
  dds::Heartbeats hb(bus, dds::kSenderWorld, s.network.deadline);
  DdsFleet fleet(bus, hb, s, grid, requests, decisions, reports);
  dds::RunFollower follower(control, status, dds::kSenderWorld, s.agents.count);
  dds::WaitWatch discovery(s.network.discovery_timeout);
  bool matched_before = false;
  for (;;) {
    // Ready only once every writer has matched every reader it will write to: samples of a
    // VOLATILE topic written before that would be lost for a late reader.
    bool matched_all = dds::matched(decisions) >= s.agents.count && dds::matched(reports) >= 1 &&
                       dds::matched(status) >= 1 && dds::matched(control) >= 1;
    for (auto* w : requests) matched_all = matched_all && dds::matched(w) >= 1;
    if (matched_all && !matched_before) spdlog::info("every agent and the coordinator matched: ready");
    matched_before = matched_before || matched_all;
    follower.announce(matched_all);
    const bool on = follower.poll([&](const dds::EpisodeStart& e) {
      if (e.episode == 0) spdlog::info("run {:016x} started", follower.run());
      fleet.begin(follower.run(), e.episode);
      const EpisodeResult r = run_episode(s, grid, world, fleet, e.starts);
      spdlog::debug("episode {}: T = {} s ({}), {} ticks, {} rounds", e.episode, r.T,
                    r.covered ? "covered" : "time-out", r.ticks, r.rounds);
    });
    if (!on) {
      spdlog::info("run over after {} episodes", follower.next_episode());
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

}  // namespace uavcov::runtime
