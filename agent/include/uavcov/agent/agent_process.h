// `uavcov agent --id I`: one UAV's AgentCore from common/ (its Brain, untrained policy and
// learner), fed over DDS (docs/architecture.md). It hears only what the world's link filter
// puts in its decision requests (neighbours within r_c), and R(T) from the coordinator.
#pragma once
#include <functional>
#include <memory>
#include <string>

#include "uavcov/dds/seams.h"
#include "uavcov/decision.h"
#include "uavcov/scenario.h"

namespace uavcov::runtime {

struct AgentJob {
  int id = 0;
  Algorithm algo = Algorithm::Miq;
  std::string save;  // checkpoint folder: the coordinator's CONTROL_CHECKPOINT writes DIR/agent-<id>.e<E>.qt
  std::string load;  // a checkpoint folder to start from (its training.json names the tables)
  // The policy of untrained episodes; empty: the algorithm's (make_untrained_policy). The
  // Python module's outside agent gives a policy written in Python (docs/python.md).
  std::function<std::unique_ptr<Policy>(const Scenario& s, const Grid& g, int agent)> untrained;
};

// The job's agent id is one of the scenario's (ScenarioError otherwise).
const Scenario& checked(const Scenario& s, const AgentJob& job);

class AgentProcess {
 public:
  // Checks the job (an agent id of the scenario, a --load checkpoint it can use: ScenarioError,
  // QTableFileError) and makes the participant and every endpoint of the agent's role.
  AgentProcess(const Scenario& s, int domain, const AgentJob& job, const dds::Seams& seams = {});
  ~AgentProcess();
  // Runs until the coordinator ends the run (returns 0). Throws dds::PeerSilent,
  // dds::HandshakeStuck, dds::DdsError, proc::Stopped (after stop() or a stop signal).
  int run();
  // From any thread: run() ends at its next step.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace uavcov::runtime
