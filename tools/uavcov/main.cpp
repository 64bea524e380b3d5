// uavcov: multi-UAV dynamic area coverage (see README.md).
#include "cli.h"

int main(int argc, char** argv) { return uavcov::cli::cli_main(argc, argv, uavcov::cli::RoleHooks{}); }
