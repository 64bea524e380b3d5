// `uavcov coordinator`: the episode lifecycle over DDS (docs/architecture.md). It waits for
// the world and every agent, starts each episode, turns the world's report into R(T) for the
// whole team, broadcasts it, and decides what comes next with the same train() the
// in-process commands use.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "uavcov/dds/seams.h"
#include "uavcov/decision.h"
#include "uavcov/scenario.h"
#include "uavcov/training.h"

namespace uavcov::runtime {

struct CoordinatorJob {
  Algorithm algo = Algorithm::Miq;
  int episodes = 1;        // untrained episodes from that many initial conditions
  bool train = false;      // or: untrained, training, greedy test from initial condition `init`
  int train_episodes = 0;  // 0: the scenario's N_T
  std::uint64_t init = 0;
  std::string scenario_file;
  std::string save;        // checkpoint folder (with --train): training.json; the agents write their tables there
  std::string resume;      // continue the checkpoint in this folder (the agents --load it); saves there too
  // After every training episode (the progress line of launch and coordinator).
  std::function<void(const TrainProgress&, int max_episodes)> progress;
};

class CoordinatorProcess {
 public:
  // Makes the participant and every endpoint of the coordinator's role (topics.h).
  CoordinatorProcess(const Scenario& s, int domain, CoordinatorJob job, const dds::Seams& seams = {});
  ~CoordinatorProcess();
  // Runs the job; returns its result (the fields of episode, eval or train, plus the fleet's).
  // Throws dds::PeerSilent, dds::DdsError, dds::ContractError, proc::Stopped (after stop() or
  // a stop signal).
  nlohmann::json run();
  // From any thread: run() ends at its next step.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace uavcov::runtime
