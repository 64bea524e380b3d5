// `uavcov agent --id I`: one UAV's Brain and learner from common/, fed over DDS
// (docs/architecture.md). It hears only what the world's link filter puts in its decision
// requests (neighbours within r_c), and R(T) from the coordinator.
#pragma once
#include <string>

#include "uavcov/decision.h"
#include "uavcov/scenario.h"

namespace uavcov::runtime {

struct AgentJob {
  int id = 0;
  Algorithm algo = Algorithm::Miq;
  std::string save;  // checkpoint folder: the coordinator's CONTROL_CHECKPOINT writes DIR/agent-<id>.e<E>.qt
  std::string load;  // a checkpoint folder to start from (its training.json names the tables)
};

// Runs until the coordinator ends the run (returns 0). Throws dds::PeerSilent,
// proc::Stopped, QTableFileError (a bad --load).
int run_agent(const Scenario& s, int domain, const AgentJob& job);

}  // namespace uavcov::runtime
