// `uavcov world`: the World of common/ driven over DDS (docs/architecture.md). It owns
// simulated time: physics, the r_c link filter, reach detection and conflict arbitration.
#pragma once
#include "uavcov/scenario.h"

namespace uavcov::runtime {

// Runs until the coordinator ends the run (returns 0). Throws dds::PeerSilent when an agent
// or the coordinator stays silent past network.deadline, proc::Stopped on a stop signal.
int run_world(const Scenario& s, int domain);

}  // namespace uavcov::runtime
