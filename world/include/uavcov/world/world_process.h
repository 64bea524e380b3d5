// `uavcov world`: the World of common/ driven over DDS (docs/architecture.md). It owns
// simulated time: physics, the r_c link filter, reach detection and conflict arbitration.
#pragma once
#include <memory>
#include <string>

#include "uavcov/dds/seams.h"
#include "uavcov/scenario.h"

namespace uavcov::runtime {

class WorldProcess {
 public:
  // Makes the participant and every endpoint of the world's role (topics.h).
  WorldProcess(const Scenario& s, int domain, const dds::Seams& seams = {});
  ~WorldProcess();
  // Runs until the coordinator ends the run (returns 0). Throws dds::PeerSilent when an agent
  // or the coordinator stays silent past network.deadline, dds::HandshakeStuck for a start-up
  // that cannot complete, proc::Stopped after stop() or a stop signal.
  int run();
  // From any thread: run() ends at its next step.
  void stop();
  // Writes the trajectory, coverage and network files of every untrained and greedy episode
  // it flies to DIR/episode-<k>/ (as `episode --out`; learning episodes are too many).
  void write_episodes(const std::string& dir);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace uavcov::runtime
