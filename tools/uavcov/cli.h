// The uavcov command line as a function: `uavcov`'s main() calls it with no seams; the fleet's
// tests call it from a binary of their own (tests/roles_under_test.cpp) with seams that put a
// lossy transport, a hung discovery or an observer between a role and DDS.
#pragma once
#include "uavcov/dds/seams.h"

namespace uavcov::cli {

// Parses argv (argv[0] the program) and runs the subcommand; returns the exit status.
int cli_main(int argc, char** argv, const dds::Seams& seams);

}  // namespace uavcov::cli
