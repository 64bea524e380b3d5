// The process roles (world, agent, coordinator) and `uavcov launch`, which starts them all
// on this host and gathers the result.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "runtime.h"
#include "uavcov/dds/bus.h"
#include "uavcov/report.h"

namespace uavcov::cli {
namespace {

volatile std::sig_atomic_t g_interrupted = 0;
void on_signal(int) { g_interrupted = 1; }


std::string hostname() {
  char buf[256] = {};
  ::gethostname(buf, sizeof buf - 1);
  return buf;
}

struct Child {
  std::string role;
  pid_t pid = -1;
  int out_fd = -1;  // the coordinator's stdout
  bool exited = false;
  int status = 0;
};

Child spawn(const std::string& role, const std::vector<std::string>& args, bool capture) {
  int pipefd[2] = {-1, -1};
  if (capture && ::pipe(pipefd) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    ::setpgid(0, 0);
    if (capture) {
      ::dup2(pipefd[1], 1);
      ::close(pipefd[0]);
      ::close(pipefd[1]);
    } else {
      const int devnull = ::open("/dev/null", O_WRONLY);
      ::dup2(devnull, 1);
    }
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    std::fprintf(stderr, "uavcov launch: cannot start %s: %s\n", role.c_str(), std::strerror(errno));
    ::_exit(127);
  }
  Child c;
  c.role = role;
  c.pid = pid;
  if (capture) {
    ::close(pipefd[1]);
    c.out_fd = pipefd[0];
    ::fcntl(c.out_fd, F_SETFL, O_NONBLOCK);
  }
  return c;
}

void kill_all(std::vector<Child>& children) {
  for (auto& c : children)
    if (!c.exited) ::kill(-c.pid, SIGTERM);
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  for (auto& c : children) {
    while (!c.exited) {
      const pid_t r = ::waitpid(c.pid, &c.status, WNOHANG);
      if (r == c.pid) {
        c.exited = true;
        break;
      }
      if (std::chrono::steady_clock::now() > until) {
        ::kill(-c.pid, SIGKILL);
        ::waitpid(c.pid, &c.status, 0);
        c.exited = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
}

std::string describe(int status) {
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("was killed by signal ") + strsignal(WTERMSIG(status));
  return "stopped";
}

}  // namespace

std::string self_exe() {
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) throw std::runtime_error("cannot find the uavcov binary (/proc/self/exe)");
  buf[n] = '\0';
  return buf;
}

int run_world_role(const Common& c, int domain) { return runtime::run_world(c.load(), domain); }

int run_agent_role(const Common& c, int domain, int id, const LaunchArgs& a) {
  return runtime::run_agent(c.load(), domain, id, parse_algorithm(a.algo), a.save, a.load);
}

int run_coordinator_role(const Common& c, int domain, const LaunchArgs& a) {
  runtime::CoordinatorJob job;
  job.algo = parse_algorithm(a.algo);
  job.episodes = a.episodes;
  job.train = a.train;
  job.train_episodes = a.train_episodes;
  job.json = c.json;
  job.scenario_file = c.scenario;
  job.save = a.save;
  return runtime::run_coordinator(c.load(), domain, job);
}

int run_launch(const Common& common, const LaunchArgs& a) {
  const Scenario s = common.load();  // bad input fails here, before any process starts
  parse_algorithm(a.algo);
  const int domain = a.domain >= 0 ? a.domain : dds::reserve_domain();
  const std::string exe = self_exe();
  std::vector<std::string> shared;
  if (!common.scenario.empty()) shared.insert(shared.end(), {"--scenario", common.scenario});
  for (const auto& set : common.sets) shared.insert(shared.end(), {"--set", set});
  if (common.seed) shared.insert(shared.end(), {"--seed", std::to_string(*common.seed)});
  shared.insert(shared.end(), {"--domain", std::to_string(domain)});
  if (s.network.transport == Transport::ShmUdp) dds::clean_shared_memory();

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Child> children;
  auto args = [&](std::vector<std::string> head) {
    head.insert(head.begin(), exe);
    head.insert(head.end(), shared.begin(), shared.end());
    return head;
  };
  try {
    children.push_back(spawn("world", args({"world"}), false));
    std::vector<std::string> coord = {"coordinator", "--json", "--algo", a.algo, "--episodes", std::to_string(a.episodes)};
    if (a.train) coord.push_back("--train");
    if (a.train_episodes > 0) coord.insert(coord.end(), {"--train-episodes", std::to_string(a.train_episodes)});
    if (!a.save.empty()) coord.insert(coord.end(), {"--save", a.save});
    children.push_back(spawn("coordinator", args(coord), true));
    for (int i = 0; i < s.agents.count; ++i) {
      std::vector<std::string> agent = {"agent", "--id", std::to_string(i), "--algo", a.algo};
      if (!a.save.empty()) agent.insert(agent.end(), {"--save", a.save});
      if (!a.load.empty()) agent.insert(agent.end(), {"--load", a.load});
      children.push_back(spawn("agent", args(agent), false));
    }
  } catch (...) {
    kill_all(children);
    throw;
  }

  std::string out;
  Child* coordinator = &children[1];
  int failed = -1;
  while (!g_interrupted) {
    char buf[65536];
    for (ssize_t n; (n = ::read(coordinator->out_fd, buf, sizeof buf)) > 0;) out.append(buf, static_cast<std::size_t>(n));
    bool all = true;
    for (std::size_t k = 0; k < children.size(); ++k) {
      Child& c = children[k];
      if (c.exited) continue;
      if (::waitpid(c.pid, &c.status, WNOHANG) == c.pid) {
        c.exited = true;
        if (!(WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0) && failed < 0) failed = static_cast<int>(k);
      }
      all = all && c.exited;
    }
    if (failed >= 0 || all) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (char buf[65536]; ;) {
    const ssize_t n = ::read(coordinator->out_fd, buf, sizeof buf);
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
  }
  if (g_interrupted || failed >= 0) {
    kill_all(children);
    if (s.network.transport == Transport::ShmUdp) dds::clean_shared_memory();
    if (g_interrupted) {
      std::fprintf(stderr, "uavcov launch: interrupted; stopped every process\n");
      return 130;
    }
    const Child& f = children[static_cast<std::size_t>(failed)];
    std::string who = f.role;
    if (f.role == "agent") who += " " + std::to_string(failed - 2);
    std::fprintf(stderr, "uavcov launch: error: %s (pid %d) %s; stopped the other processes\n", who.c_str(), f.pid,
                 describe(f.status).c_str());
    return 1;
  }
  if (s.network.transport == Transport::ShmUdp) dds::clean_shared_memory();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uavcov launch: error: the coordinator printed no result (%s)\n", e.what());
    return 1;
  }
  nlohmann::json procs = nlohmann::json::array();
  const std::string host = hostname();
  for (std::size_t k = 0; k < children.size(); ++k) {
    nlohmann::json p = {{"role", children[k].role}, {"pid", children[k].pid}, {"host", host}};
    if (children[k].role == "agent") p["id"] = static_cast<int>(k) - 2;
    procs.push_back(p);
  }
  j["processes"] = procs;
  j["run_wall_s"] = j.value("wall_s", 0.0);
  j["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!a.out.empty()) {
    j["files"] = {{"result", a.out + "/result.json"}};
    write_file_atomic(a.out + "/result.json", j.dump(2) + "\n");
  }
  if (common.json) {
    std::cout << j.dump() << std::endl;
  } else {
    if (!a.out.empty()) std::printf("launch: results in %s/result.json\n", a.out.c_str());
    if (j.contains("T_final"))
      std::printf("launch: %d processes over DDS (domain %d): untrained T = %.2f s, trained T = %.2f s after %d episodes\n",
                  static_cast<int>(children.size()), domain, j["T_untrained"].get<double>(), j["T_final"].get<double>(),
                  j["episodes"].get<int>());
    else if (j.contains("T_mean"))
      std::printf("launch: %d processes over DDS (domain %d): T mean %.2f s over %d episodes\n",
                  static_cast<int>(children.size()), domain, j["T_mean"].get<double>(), j["inits"].get<int>());
    else
      std::printf("launch: %d processes over DDS (domain %d): T = %.2f s, hash %s\n", static_cast<int>(children.size()),
                  domain, j["T"].get<double>(), j["trajectory_hash"].get<std::string>().c_str());
  }
  return 0;
}

}  // namespace uavcov::cli
