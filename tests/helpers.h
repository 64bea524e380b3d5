#pragma once
#include <sys/wait.h>

#include <cstdio>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <vector>

#include "uavcov/actions.h"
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

inline ActionSet set_of(std::initializer_list<int> actions) {
  ActionSet s;
  for (int a : actions) s.add(a);
  return s;
}

// Runs a shell command; its exit status and standard output.
struct Shell {
  int status = -1;
  std::string out;
};
inline Shell shell(const std::string& cmd) {
  Shell r;
  FILE* f = popen(cmd.c_str(), "r");
  if (!f) throw std::runtime_error("popen failed: " + cmd);
  char buf[8192];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, f)) > 0) r.out.append(buf, n);
  const int st = pclose(f);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

}  // namespace uavcov::test
