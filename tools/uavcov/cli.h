// The uavcov command line as a function: `uavcov`'s main() calls it with no seams; the fleet's
// tests call it from a binary of their own (tests/roles_under_test.cpp) with seams that put a
// lossy transport, a hung discovery or an observer between a role and DDS.
#pragma once
#include <functional>
#include <memory>

#include "uavcov/dds/seams.h"
#include "uavcov/decision.h"

namespace uavcov::cli {

// What a host program puts into the roles it runs through the command line: the DDS seams
// (the tests), and the policy of an agent role's untrained episodes instead of the
// algorithm's built-in one (the Python module's outside agent, docs/python.md).
struct RoleHooks {
  dds::Seams seams;
  std::function<std::unique_ptr<Policy>(const Scenario& s, const Grid& g, int agent)> untrained_policy;
};

// Parses argv (argv[0] the program) and runs the subcommand; returns the exit status.
int cli_main(int argc, char** argv, const RoleHooks& hooks);
inline int cli_main(int argc, char** argv, const dds::Seams& seams) { return cli_main(argc, argv, RoleHooks{seams, {}}); }

}  // namespace uavcov::cli
