// The process roles of the distributed runtime (docs/architecture.md).
#pragma once
#include <cstdint>
#include <string>

#include "uavcov/decision.h"
#include "uavcov/scenario.h"

namespace uavcov::runtime {

// `uavcov world`: physics, link filter, decisions' arbitration; exits when the run is over.
int run_world(const Scenario& s, int domain);

// `uavcov agent --id I`: one UAV's brain and learner; exits when the run is over.
// `save`: write DIR/agent-<id>.qt when the run is over; `load`: start from it.
int run_agent(const Scenario& s, int domain, int id, Algorithm algo, const std::string& save = "",
              const std::string& load = "");

struct CoordinatorJob {
  Algorithm algo = Algorithm::Miq;
  int episodes = 1;        // untrained episodes from that many initial conditions
  bool train = false;      // or: untrained, training, greedy test from initial condition `init`
  int train_episodes = 0;  // 0: the scenario's N_T
  std::uint64_t init = 0;
  bool json = false;
  std::string scenario_file;
  std::string save;        // DIR/training.json (with --train); the agents write their tables there
};
// `uavcov coordinator`: episode lifecycle, R(T), convergence; prints the result.
int run_coordinator(const Scenario& s, int domain, const CoordinatorJob& job);

}  // namespace uavcov::runtime
