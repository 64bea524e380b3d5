#pragma once
#include <string>
#include <vector>

#include "uavcov/scenario.h"

namespace uavcov::test {

inline std::string source_dir() { return UAVCOV_SOURCE_DIR; }
inline std::string paper_file(int rc) { return source_dir() + "/scenarios/paper/rc" + std::to_string(rc) + ".yaml"; }
inline Scenario paper(int rc = 50) { return load_scenario(paper_file(rc), {}); }
inline Scenario with(Scenario s, const std::vector<std::string>& sets) {
  for (const auto& a : sets) apply_override(s, a);
  s.validate();
  return s;
}

}  // namespace uavcov::test
