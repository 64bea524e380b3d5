// The fleet's contract (idl/src/trust.cpp): what every process of a fleet must agree on
// before a run, decided per key by the key table's scope (docs/keys.md).
#include <catch2/catch.hpp>

#include "helpers.h"
#include "uavcov/dds/trust.h"

using namespace uavcov;
using namespace uavcov::dds;
using Catch::Matchers::Contains;

namespace {
std::string mismatch(const std::vector<std::string>& theirs) {
  const Scenario mine = test::paper(50);
  return contract_mismatch(contract_of(mine, "coordinator", "miq"), contract_of(test::with(mine, theirs), "agent 2", "miq"),
                           "agent 2 (pid 1 on h)");
}
}  // namespace

TEST_CASE("a contract refuses an agent that learns with other parameters, naming the key and both values",
          "[trust][unit]") {
  // issue 21's defect: agent 2 with other MI-Q parameters trained on in a fleet, unnoticed.
  CHECK_THAT(mismatch({"miq.p_start=0.2", "miq.lambda_d=0.5"}),
             Contains("agent 2 (pid 1 on h) runs another scenario: key miq.p_start = 0.2 there, 1 here"));
  CHECK_THAT(mismatch({"mcq.w=0.25"}), Contains("key mcq.w = 0.25 there, 0.5 here"));
  CHECK_THAT(mismatch({"training.stop_unchanged=3"}), Contains("key training.stop_unchanged = 3 there, 10 here"));
  CHECK_THAT(mismatch({"record.near_miss=2"}), Contains("key record.near_miss = 2 there, 1 here"));
  CHECK_THAT(mismatch({"comm.radius=20"}), Contains("key comm.radius = 20 there, 50 here"));
  CHECK_THAT(mismatch({"seed=2"}), Contains("key seed = 2 there, 1 here"));
}

TEST_CASE("deployment keys stay out of the contract: processes may differ in how they are deployed", "[trust][unit]") {
  for (const std::string set : {"network.deadline=5", "network.transport=shm_udp", "network.discovery_timeout=9",
                                "network.heartbeat_period=0.2", "training.checkpoint_every=7", "security.dir=/tmp/x"})
    CHECK(mismatch({set}).empty());
}

TEST_CASE("every key of the table is in the contract unless its scope is deployment", "[trust][unit]") {
  const Scenario s = test::paper(50);
  const std::vector<std::string> values = contract_values(s);
  for (const KeyInfo& k : scenario_keys()) {
    INFO(k.key << " (scope " << k.scope << ")");
    bool in = false;
    for (const auto& kv : values) in = in || kv.rfind(k.key + "=", 0) == 0;
    CHECK(in == (k.scope != "deployment"));
  }
}
