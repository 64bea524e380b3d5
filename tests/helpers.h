#pragma once
#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "uavcov/actions.h"
#include "uavcov/scenario.h"

namespace uavcov::test {

inline std::string source_dir() { return UAVCOV_SOURCE_DIR; }
// The bytes of a file ("" when it cannot be read).
inline std::string read_all(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream o;
  o << f.rdbuf();
  return o.str();
}
// An empty folder of this test process's own: /tmp/uavcov-test-<prefix>-<name>-<pid>.
inline std::string fresh_dir(const std::string& prefix, const std::string& name) {
  const std::string d = "/tmp/uavcov-test-" + prefix + "-" + name + "-" + std::to_string(::getpid());
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}
inline std::string paper_file(int rc) { return source_dir() + "/scenarios/paper/rc" + std::to_string(rc) + ".yaml"; }
inline Scenario paper(int rc = 50) { return load_scenario(paper_file(rc), {}); }
inline Scenario with(Scenario s, const std::vector<std::string>& sets) {
  for (const auto& a : sets) apply_override(s, a);
  s.validate();
  return s;
}

// A network without DDS Security, for a test's own participants (the default is secured).
inline NetworkConfig plain_network() {
  NetworkConfig n;
  n.security_enabled = false;
  return n;
}

inline ActionSet set_of(std::initializer_list<int> actions) {
  ActionSet s;
  for (int a : actions) s.add(a);
  return s;
}

// A DDS domain for a test's fleet: locked against the other tests of this host (a lock of
// their own, held for this test process's life) and free of any uavcov launch now (its lock
// is taken and released: `launch --domain D` takes it again).
inline int free_domain() {
  const int start = 20 + static_cast<int>(::getpid() % 150);
  for (int k = 0; k < 180; ++k) {
    const int d = 20 + (start - 20 + k) % 180;
    const std::string mine = "/tmp/uavcov-test-domain-" + std::to_string(d) + ".lock";
    const int fd = ::open(mine.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd);
      continue;
    }
    const std::string real = "/tmp/uavcov-domain-" + std::to_string(d) + ".lock";
    const int rfd = ::open(real.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    const bool free_now = rfd >= 0 && ::flock(rfd, LOCK_EX | LOCK_NB) == 0;
    if (rfd >= 0) ::close(rfd);
    if (free_now) return d;  // the test lock stays held: no other test takes d
    ::close(fd);
  }
  throw std::runtime_error("no free DDS domain for a test");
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
