// The fleet's roles with faults of the tests' own, injected through the seams (seams.h) that
// production code leaves open, never through hooks inside it. Run as a wrapper of a role by
// `uavcov launch --wrap ROLE='uavcov_roles_under_test FLAGS'`, which appends the role's own
// command line (the uavcov binary, then its arguments), or by hand:
//
//   uavcov_roles_under_test [FLAGS] [/path/to/uavcov] world|agent|coordinator ARGS...
//
// FLAGS:
//   --die-at-reward E  an agent dies (SIGKILL) when the episodic reward of episode E reaches it,
//                      before it learns: a death between episodes, which only the coordinator
//                      waits on
//   --drop-report E    the world's report of episode E is lost on the way, as a transport
//                      that drops it would
//   --hang-at-exit     the role does not end once its run is over, as a participant teardown
//                      that hangs in Fast DDS
//   --hide PEER        the first start of the process sees participant "uavcov PEER" as if its
//                      endpoints never matched and its handshake never completed (the Fast DDS
//                      2.9.1 races the start-up watches for); a process that starts again
//                      (--start-attempt) sees it as it is
#include <signal.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "cli.h"
#include "uavcov/dds/topics.h"

namespace {
using namespace uavcov;

struct Faults : dds::SendFilter, dds::DiscoveryView, dds::RoleEvents {
  long die_at_reward = -1, drop_report = -1;
  bool hang_at_exit = false;
  std::string hide;  // "uavcov world"

  bool pass(const dds::TopicSpec& t, int, const msg::Stamp& stamp) override {
    if (t.id == dds::TopicId::Report && static_cast<long>(stamp.episode()) == drop_report) {
      spdlog::warn("roles under test: the report of episode {} is lost on the way", stamp.episode());
      return false;
    }
    return true;
  }
  bool hides(const std::string& participant) const override { return participant == hide; }
  void reward(int agent, std::uint32_t episode) override {
    if (static_cast<long>(episode) != die_at_reward) return;
    spdlog::warn("roles under test: agent {} dies at the reward of episode {}", agent, episode);
    spdlog::default_logger()->flush();
    ::raise(SIGKILL);
  }
  void run_over(const std::string& role) override {
    if (!hang_at_exit) return;
    spdlog::warn("roles under test: the {} does not end", role);
    for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
  }
};

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr, "uavcov_roles_under_test: %s\n", why.c_str());
  std::exit(2);
}
}  // namespace

int main(int argc, char** argv) {
  Faults f;
  std::vector<char*> args = {argv[0]};
  int k = 1;
  auto value = [&](const char* flag) -> std::string {
    if (k + 1 >= argc) usage(std::string(flag) + " needs a value");
    return argv[++k];
  };
  for (; k < argc && std::strncmp(argv[k], "--", 2) == 0; ++k) {
    const std::string flag = argv[k];
    if (flag == "--die-at-reward")
      f.die_at_reward = std::stol(value("--die-at-reward"));
    else if (flag == "--drop-report")
      f.drop_report = std::stol(value("--drop-report"));
    else if (flag == "--hang-at-exit")
      f.hang_at_exit = true;
    else if (flag == "--hide")
      f.hide = "uavcov " + value("--hide");
    else
      usage("unknown flag " + flag);
  }
  // The uavcov binary a wrapper is given before the role's arguments (a path): this binary
  // runs the role itself.
  if (k < argc && std::strchr(argv[k], '/') != nullptr) ++k;
  bool again = false;
  for (int j = k; j < argc; ++j) {
    again = again || std::string(argv[j]) == "--start-attempt";
    args.push_back(argv[j]);
  }
  if (again) f.hide.clear();  // a new participant: the race is behind it
  args.push_back(nullptr);
  dds::Seams seams;
  seams.send = &f;
  seams.discovery = f.hide.empty() ? nullptr : &f;
  seams.events = &f;
  return cli::cli_main(static_cast<int>(args.size()) - 1, args.data(), seams);
}
