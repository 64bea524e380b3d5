// `uavcov agent --id I`: one UAV's Brain and learner from common/, fed over DDS. It hears
// only what the world's link filter puts in its decision requests (neighbours within r_c),
// and R(T) from the coordinator.
#include <chrono>
#include <cstdio>
#include <memory>

#include "../world/runtime.h"
#include "uavcov/dds/convert.h"
#include "uavcov/learners.h"
#include "uavcov/training.h"

namespace uavcov::runtime {
namespace {
using Clock = std::chrono::steady_clock;
}  // namespace

int run_agent(const Scenario& s, int domain, int id, Algorithm algo) {
  if (id < 0 || id >= s.agents.count)
    throw ScenarioError("--id: agent " + std::to_string(id) + " does not exist (agents.count = " +
                        std::to_string(s.agents.count) + ")");
  if (algo == Algorithm::Mcq)
    throw ScenarioError("--algo mcq: MC-Q's cooperative update (5.2) over DDS is not implemented yet; use miq");
  dds::Bus bus(domain, s.network, "uavcov agent " + std::to_string(id));
  auto* control = bus.reader(dds::kTopicControl, dds::fdds::TypeSupport(new msg::EpisodeControlPubSubType()));
  auto* requests = bus.reader(dds::kTopicRequest, dds::fdds::TypeSupport(new msg::DecisionRequestPubSubType()));
  auto* rewards = bus.reader(dds::kTopicReward, dds::fdds::TypeSupport(new msg::EpisodicRewardPubSubType()));
  auto* decisions = bus.writer(dds::kTopicDecision, dds::fdds::TypeSupport(new msg::GammaDecisionPubSubType()));
  auto* status = bus.writer(dds::kTopicStatus, dds::fdds::TypeSupport(new msg::AgentStatusPubSubType()));

  const Grid grid(s.area.width, s.area.height, s.sensing_radius);
  // The untrained policy, and the learner (seeded as in the in-process Team).
  Brain untrained(grid, id, make_untrained_policy(algo, s.decision.tie_break));
  auto learner_owned = std::make_unique<MiqLearner>(s, grid, id, s.seed);
  MiqLearner* learner = learner_owned.get();
  Brain learning(grid, id, std::move(learner_owned));
  Brain* brain = nullptr;

  std::uint64_t run = 0;
  std::uint32_t episode = 0, next_episode = 0;
  bool in_episode = false;
  std::vector<NeighbourView> views;
  std::vector<CellSet> maps;
  std::vector<msg::DecisionRequest> pending;
  auto last = Clock::now();
  auto announced = Clock::now() - std::chrono::seconds(1);
  for (;;) {
    // Ready only once every writer has matched its readers (see world_node.cpp).
    const bool matched_all = dds::matched(decisions) >= 1 && dds::matched(status) >= 1 && dds::matched(control) >= 1 &&
                             dds::matched(requests) >= 1 && dds::matched(rewards) >= 1;
    if (run == 0 && matched_all && Clock::now() - announced > std::chrono::milliseconds(200)) {
      msg::AgentStatus ready;
      ready.header(dds::stamp(0, dds::kReadyEpisode, -1, static_cast<std::int16_t>(id)));
      status->write(&ready);
      announced = Clock::now();
    }
    bool over = false;
    dds::drain<msg::EpisodeControl>(control, [&](const msg::EpisodeControl& c) {
      const auto& h = c.header();
      if (run == 0 && c.command() == 1 && h.episode() == 0) run = h.run();
      if (h.run() != run) return;
      if (c.command() == 2) {
        over = true;
        return;
      }
      const auto& v = c.starts();
      if (static_cast<int>(v.size()) != 2 * s.agents.count)
        throw dds::DdsError("episode control: " + std::to_string(v.size()) + " start values");
      if (c.mode() > 2) throw dds::DdsError("episode control: mode " + std::to_string(c.mode()));
      const auto mode = static_cast<EpisodeMode>(c.mode());
      brain = mode == EpisodeMode::Untrained ? &untrained : &learning;
      learner->set_training(mode == EpisodeMode::Learning);
      brain->reset(grid.nearest(Vec2(v[2 * static_cast<std::size_t>(id)], v[2 * static_cast<std::size_t>(id) + 1])));
      if (h.episode() != next_episode) return;  // a repeat
      ++next_episode;
      episode = h.episode();
      in_episode = true;
      last = Clock::now();
    });
    if (over) return 0;
    // Requests of an episode whose start has not reached us yet wait (the world may hear the
    // coordinator before we do); requests of older episodes or runs are dropped.
    dds::drain<msg::DecisionRequest>(requests, [&](const msg::DecisionRequest& m) {
      if (m.agent() == id && (run == 0 || m.header().run() == run)) pending.push_back(m);
    });
    for (std::size_t k = 0; k < pending.size();) {
      const msg::DecisionRequest& m = pending[k];
      const auto& h = m.header();
      if (run == 0 || h.episode() >= next_episode) {  // its episode has not started here yet
        ++k;
        continue;
      }
      if (h.run() != run || h.episode() != episode || !in_episode) {
        pending.erase(pending.begin() + static_cast<std::ptrdiff_t>(k));  // stale
        continue;
      }
      const DecisionRequest req = dds::request_of(m, grid, s.agents.count, views, maps);
      brain->policy().commit();  // the deferred updates of earlier ticks (none for MI-Q)
      const Decision d = brain->decide(req);
      msg::GammaDecision out;
      out.header(dds::stamp(run, episode, h.tick(), static_cast<std::int16_t>(id)));
      dds::decision_msg(d, brain->map(), m.round(), out);
      decisions->write(&out);
      last = Clock::now();
      pending.erase(pending.begin() + static_cast<std::ptrdiff_t>(k));
    }
    dds::drain<msg::EpisodicReward>(rewards, [&](const msg::EpisodicReward& m) {
      const auto& h = m.header();
      if (h.run() != run || h.episode() != episode || !in_episode) return;  // stale
      const auto nb = dds::neighbours_of(m.final_neighbours(), s.agents.count, "episodic reward");
      EpisodeEnd end;
      end.R = m.R();
      end.T = m.T();
      end.ticks = m.ticks();
      end.neighbours = nb[static_cast<std::size_t>(id)].data();
      end.neighbour_count = static_cast<int>(nb[static_cast<std::size_t>(id)].size());
      brain->policy().commit();
      brain->policy().end_episode(end);
      brain->policy().commit();
      in_episode = false;
      msg::AgentStatus done;
      done.header(dds::stamp(run, episode, m.ticks() - 1, static_cast<std::int16_t>(id)));
      done.q_entries(learner->table().size());
      done.q_checksum(table_checksum(learner->table()));
      status->write(&done);
      last = Clock::now();
    });
    const double limit = run == 0 ? s.network.discovery_timeout : s.network.deadline;
    if (std::chrono::duration<double>(Clock::now() - last).count() > limit) {
      std::fprintf(stderr, "uavcov agent %d: error: nothing from the world or coordinator for %.0f s; exiting\n", id,
                   limit);
      return 1;
    }
    bus.wait(0.1);
  }
}

}  // namespace uavcov::runtime
