// The process roles (world, agent, coordinator) and `uavcov launch`, which starts them all
// on this host and gathers the result.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <cmath>
#include <vector>

#include "commands.h"
#include "record_commands.h"
#include "progress.h"
#include "uavcov/agent/agent_process.h"
#include "uavcov/coordinator/coordinator_process.h"
#include "uavcov/dds/bus.h"
#include "uavcov/dds/security.h"
#include "uavcov/faults.h"
#include "uavcov/fileio.h"
#include "uavcov/report.h"
#include "uavcov/world/world_process.h"

// Last: cpp-httplib's system headers break Eigen's templates when included before them.
#include <httplib.h>

namespace uavcov::cli {
namespace {

std::string hostname() {
  char buf[256] = {};
  ::gethostname(buf, sizeof buf - 1);
  return buf;
}

}  // namespace

Child spawn(const std::string& role, const std::vector<std::string>& args, bool capture, const std::string& log,
            bool stderr_to_log) {
  int pipefd[2] = {-1, -1};  // close-on-exec: no other child inherits this one's pipe
  if (capture && ::pipe2(pipefd, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    ::setpgid(0, 0);
    // The launcher blocks the stop signals for its own signal thread; the child starts
    // with them unblocked, and gets SIGTERM when the launcher dies, however it dies.
    sigset_t all;
    sigfillset(&all);
    ::sigprocmask(SIG_UNBLOCK, &all, nullptr);
    proc::die_with_parent(parent);
    if (capture) {
      ::dup2(pipefd[1], 1);
      ::close(pipefd[0]);
      ::close(pipefd[1]);
    } else {
      const int devnull = ::open("/dev/null", O_WRONLY);
      ::dup2(devnull, 1);
    }
    if (stderr_to_log) {
      const int lf = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (lf >= 0)
        ::dup2(lf, 2);
      else  // its messages come here instead of being lost
        std::fprintf(stderr, "uavcov: cannot write the log %s of %s: %s\n", log.c_str(), role.c_str(), std::strerror(errno));
    }
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execvp(argv[0], argv.data());
    std::fprintf(stderr, "uavcov: cannot start %s (%s): %s\n", role.c_str(), argv[0], std::strerror(errno));
    ::_exit(127);
  }
  Child c;
  c.role = role;
  c.pid = pid;
  c.log = log;
  if (capture) {
    ::close(pipefd[1]);
    c.out_fd = pipefd[0];
    ::fcntl(c.out_fd, F_SETFL, O_NONBLOCK);
  }
  return c;
}

void stop_all(std::vector<Child>& children) {
  for (auto& c : children)
    if (!c.exited) ::kill(-c.pid, SIGTERM);
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  for (auto& c : children) {
    while (!c.exited) {
      if (::waitpid(c.pid, &c.status, WNOHANG) == c.pid) {
        c.exited = true;
        break;
      }
      if (std::chrono::steady_clock::now() > until) {
        spdlog::warn("{} (pid {}) did not stop within 3 s of SIGTERM: killed", c.role, c.pid);
        ::kill(-c.pid, SIGKILL);
        ::waitpid(c.pid, &c.status, 0);
        c.exited = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
}

namespace {

std::string describe(int status) {
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("was killed by signal ") + strsignal(WTERMSIG(status));
  return "stopped";
}

// A child's exit record (proc::write_exit_record), written next to its log; null when it
// wrote none (it was killed, or crashed, before it could).
nlohmann::json exit_record_of(const Child& c) {
  const std::string path = c.log.substr(0, c.log.size() - 4) + ".exit.json";
  std::ifstream in(path);
  if (!in) return nullptr;
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  return j.is_object() ? j : nlohmann::json(nullptr);
}
std::string record_text(const nlohmann::json& r, const char* field) {
  return r.is_object() && r.contains(field) && r[field].is_string() ? r[field].get<std::string>() : std::string();
}

// 'T' when a process is stopped (SIGSTOP), its state letter otherwise.
char state_of(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat;
  std::getline(in, stat);
  const auto p = stat.rfind(')');
  return p == std::string::npos || p + 2 >= stat.size() ? '?' : stat[p + 2];
}

// The one line that says why a fleet failed: who went silent or died, and who said so, from
// the failed process's exit record.
std::string blame(const std::vector<Child>& children, const Child& failed) {
  const nlohmann::json r = exit_record_of(failed);
  const std::string cause = record_text(r, "cause"), message = record_text(r, "message");
  const std::string head = failed.role + " (pid " + std::to_string(failed.pid) + ") " + describe(failed.status);
  if (cause == "silent") {
    std::string who = record_text(r, "silent");
    for (const Child& c : children)
      if (c.role == who && !c.exited && state_of(c.pid) == 'T') who += " (pid " + std::to_string(c.pid) + ", stopped)";
    return who + " went silent: " + failed.role + " reported: " + message;
  }
  if (cause == "scripted-kill")
    return head + " (scripted: faults.processes); a checkpoint is continued with launch --train --resume DIR";
  return head + (message.empty() ? std::string() : ": " + message);
}

// The shared-memory files of Fast DDS that the launcher's children use. A child that dies
// without deleting its entities (SIGKILL, a crash) leaves its segments and port files in
// /dev/shm, and `fastdds shm clean` does not find them (docs/dds-notes.md 13): the launcher notes
// every /dev/shm file its children map or hold open while they run, and once they are all
// gone it removes those that no process on the host maps or holds any more.
class ShmTracker {
 public:
  void sample(pid_t pid) {
    const std::string proc = "/proc/" + std::to_string(pid);
    collect(proc, paths_);
  }
  // Returns the files removed.
  int release() {
    std::set<std::string> in_use;
    std::error_code ec;
    for (std::filesystem::directory_iterator it("/proc", ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (name.find_first_not_of("0123456789") != std::string::npos) continue;
      collect(it->path().string(), in_use);
    }
    int removed = 0;
    auto remove = [&](const std::string& p) {
      if (in_use.count(p) || !std::filesystem::exists(p, ec)) return false;
      if (::unlink(p.c_str()) != 0) return false;
      ++removed;
      return true;
    };
    for (const std::string& p : paths_)
      if (remove(p)) remove("/dev/shm/sem." + p.substr(9) + "_mutex");  // a port's named mutex goes with it
    return removed;
  }

 private:
  static void collect(const std::string& proc, std::set<std::string>& out) {
    std::ifstream maps(proc + "/maps");
    for (std::string line; std::getline(maps, line);) {
      const auto p = line.find("/dev/shm/");
      if (p != std::string::npos) out.insert(line.substr(p, line.find(" (deleted)") == std::string::npos ? std::string::npos : line.find(" (deleted)") - p));
    }
    std::error_code ec;
    for (std::filesystem::directory_iterator it(proc + "/fd", ec), end; !ec && it != end; it.increment(ec)) {
      const std::string target = std::filesystem::read_symlink(it->path(), ec).string();
      if (!ec && target.rfind("/dev/shm/", 0) == 0) out.insert(target);
    }
  }
  std::set<std::string> paths_;
};

}  // namespace

std::string self_exe() {
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) throw std::runtime_error("cannot find the uavcov binary (/proc/self/exe)");
  buf[n] = '\0';
  return buf;
}

namespace {
// --algo of a launch or role: one that learns wherever the command trains or keeps tables.
Algorithm algorithm_of(const LaunchArgs& a, const std::string& command) {
  if (a.train || !a.load.empty() || !a.save.empty() || !a.resume.empty())
    return parse_learning_algorithm(a.algo, command + (a.train ? " --train" : " --load/--save/--resume"));
  return parse_algorithm(a.algo);
}
}  // namespace

namespace {
// A role started by hand is secured by default: it needs the fleet's security files.
const Scenario& secured_or_told(const Scenario& s) {
  if (s.network.security_enabled && s.network.security.empty())
    throw std::invalid_argument(
        "security is on by default (security.enabled): give --set security.dir=DIR, the files of `uavcov security init DIR "
        "--agents " + std::to_string(s.agents.count) + "` (one folder for the whole fleet), or --insecure to run without DDS "
        "Security, where anyone on the domain can join or forge samples (docs/security.md)");
  if (!s.network.security_enabled)
    spdlog::warn("without DDS Security (--insecure or security.enabled: false): anyone on the domain can join this fleet "
                 "or forge its samples; what the fleet detects ends the run, and the result says it was made so");
  return s;
}
}  // namespace

int run_world_role(const Common& c, int domain, const dds::Seams& seams, const std::string& out) {
  const Scenario s = c.load();
  secured_or_told(s);
  if (!out.empty()) check_writable_folder(out, "--out");
  runtime::WorldProcess world(s, domain, seams);
  if (!out.empty()) world.write_episodes(out);
  return world.run();
}

int run_agent_role(const Common& c, int domain, int id, const LaunchArgs& a, const dds::Seams& seams,
                   const std::function<std::unique_ptr<Policy>(const Scenario&, const Grid&, int)>& untrained) {
  runtime::AgentJob job;
  job.id = id;
  job.untrained = untrained;
  job.algo = algorithm_of(a, "agent");
  job.save = a.save;
  job.load = a.load;
  const Scenario s = c.load();
  runtime::checked(s, job);
  secured_or_told(s);
  if (!job.save.empty()) check_writable_folder(job.save, "--save");
  runtime::AgentProcess agent(s, domain, job, seams);
  return agent.run();
}

int run_coordinator_role(const Common& c, int domain, const LaunchArgs& a, const dds::Seams& seams) {
  const Scenario s = c.load();
  secured_or_told(s);
  runtime::CoordinatorJob job;
  job.algo = algorithm_of(a, "coordinator");
  job.episodes = a.episodes;
  job.train = a.train;
  job.train_episodes = a.train_episodes;
  job.scenario_file = c.scenario;
  job.save = a.save.empty() ? a.resume : a.save;
  job.resume = a.resume;
  if (!job.resume.empty() && !job.train) throw std::invalid_argument("--resume: only with --train");
  if (!job.save.empty()) check_writable_folder(job.save, "--save");
  ProgressLine line(std::string(algorithm_name(job.algo)) + " over DDS", a.progress_json ? ProgressMode::Off : progress_mode());
  if (a.progress_json) {
    job.progress = [](const TrainProgress& p, int total) {
      std::cout << nlohmann::json{{"progress", {{"episode", p.episode}, {"total", total}, {"T", p.T}, {"T_best", p.T_best}}}}
                       .dump()
                << std::endl;
    };
  } else if (line.on()) {
    job.progress = [&line](const TrainProgress& p, int total) { line.update(p, total); };
  }
  runtime::CoordinatorProcess coordinator(s, domain, std::move(job), seams);
  nlohmann::json j = coordinator.run();
  j["made"] = made(c, s, true);
  if (c.json || a.progress_json) {
    std::cout << j.dump() << std::endl;
  } else {
    std::printf("coordinator: %d episodes over DDS in %.2f s\n", j["simulated_episodes"].get<int>(),
                j["wall_s"].get<double>());
  }
  return 0;
}

// kMaxAgentsSimpleDiscovery (commands.h): the largest fleet `launch` starts on one host with
// Fast DDS's simple discovery; above it, a discovery server of its own (docs/architecture.md):
// above 30 agents simple discovery aborts, and above 10 its lease announcements, every
// participant's to every other four times per network.liveliness, cost more than the fleet's
// own traffic (N = 30: 4,000 datagrams a second; the fleet's wall time per simulated tick
// falls by 38 % with a server).
// With DDS Security the server authenticates with an identity of its own (security init's
// discovery-server.xml); a folder made before it had one: simple discovery up to 30 agents.
constexpr int kMaxAgentsSimpleDiscoveryNoServerIdentity = 30;

// The most agents one host can carry: each role has a participant id of its own
// (dds::participant_id_of), and ids above dds::kMaxParticipantId would take the next
// domain's ports.
constexpr int kMaxAgentsOneHost = dds::kMaxParticipantId - 1;

// The most MC-Q agents one host's discovery matched: MC-Q's ξ exchange gives each agent a
// query and an answer writer to every other agent, 2 (N - 1) endpoints more than MI-Q's 7,
// and with launch's discovery server Fast DDS 2.9.1 matched them all at 50 agents (2 of 2
// launches, 12.7-13.3 s of discovery) and never at 55 or 60 (3 of 3, one given 160 s):
// docs/architecture.md, "Fleets of more than 10 agents on one host".
constexpr int kMaxMcqAgentsOneHost = 50;

// A free UDP port on 127.0.0.1 (the kernel's choice; free when asked).
int free_udp_port() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  int port = -1;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 && ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0)
    port = ntohs(a.sin_port);
  ::close(fd);
  if (port <= 0) throw std::runtime_error("no free UDP port on 127.0.0.1 for the discovery server");
  return port;
}

// The launcher's own discovery server, stopped with it (stop_all: SIGTERM, SIGKILL after 3 s). It
// does not remove its shared-memory files when stopped: the launcher does (ShmTracker).
struct DiscoveryServer {
  Child c;
  ShmTracker shm;
  // Returns the server's GUID prefix as it prints it ("" when it printed none in 5 s): under
  // DDS Security it is derived from the server's certificate, not server id 0's default, and
  // Fast DDS 2.9.1's clients must be told it (network.discovery_server IP:PORT@PREFIX).
  std::string start(const std::string& bin, int port, const std::string& profile) {
    std::vector<std::string> args = {bin, "-i", "0", "-l", "127.0.0.1", "-p", std::to_string(port)};
    if (!profile.empty()) args.insert(args.end(), {"-x", profile});
    c = spawn("discovery server", args, !profile.empty(), "");
    std::string prefix;
    if (!profile.empty()) {
      std::string out;
      const std::string tag = "Server GUID prefix: ";
      const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
      while (std::chrono::steady_clock::now() < until) {
        char buf[4096];
        for (ssize_t n; (n = ::read(c.out_fd, buf, sizeof buf)) > 0;) out.append(buf, static_cast<std::size_t>(n));
        const std::size_t at = out.find(tag);
        if (at != std::string::npos && out.find('\n', at) != std::string::npos) {
          prefix = out.substr(at + tag.size(), 35);
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    // Its files exist by now (a secured server that has printed its prefix is up: the files
    // are noted again when it stops).
    if (prefix.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(300));
    shm.sample(c.pid);
    return prefix;
  }
  ~DiscoveryServer() {
    if (c.pid <= 0) return;
    shm.sample(c.pid);
    std::vector<Child> one{c};
    stop_all(one);
    shm.release();
  }
};

std::shared_ptr<void> start_local_discovery_server(const std::string& what, std::string& where, const std::string& profile) {
  const std::string bin = "/usr/bin/fast-discovery-server";
  if (::access(bin.c_str(), X_OK) != 0)
    throw std::invalid_argument(what + " on one host needs a discovery server, and " + bin +
                                " (Debian's fastdds-tools) is missing; or set network.discovery_server to one of yours");
  auto server = std::make_shared<DiscoveryServer>();
  const int port = free_udp_port();
  const std::string prefix = server->start(bin, port, profile);
  if (!profile.empty() && prefix.size() != 35)
    throw std::runtime_error("the secured discovery server (" + bin + " -x " + profile + ") did not say its GUID prefix");
  where = "127.0.0.1:" + std::to_string(port) + (profile.empty() ? std::string() : "@" + prefix);
  return server;
}

namespace {
// --wrap ROLE=COMMAND, each: the role (world, coordinator, agent: every agent, agent-<i>) and
// COMMAND's words (split at spaces).
std::vector<std::pair<std::string, std::vector<std::string>>> parse_wraps(const std::vector<std::string>& wraps, int agents) {
  std::vector<std::pair<std::string, std::vector<std::string>>> out;
  for (const std::string& w : wraps) {
    const auto eq = w.find('=');
    const std::string role = eq == std::string::npos ? std::string() : w.substr(0, eq);
    bool known = role == "world" || role == "coordinator" || role == "agent";
    if (role.rfind("agent-", 0) == 0 && role.size() > 6 && role.size() < 12 &&
        role.find_first_not_of("0123456789", 6) == std::string::npos)
      known = std::stoi(role.substr(6)) < agents;
    std::vector<std::string> words;
    std::istringstream in(eq == std::string::npos ? std::string() : w.substr(eq + 1));
    for (std::string word; in >> word;) words.push_back(word);
    if (!known || words.empty())
      throw std::invalid_argument("--wrap " + w + ": give ROLE=COMMAND, ROLE one of world, coordinator, agent, agent-0.." +
                                  "agent-" + std::to_string(agents - 1));
    out.emplace_back(role, std::move(words));
  }
  return out;
}
}  // namespace

namespace {
// The identities of one launch (docs/security.md, "Secure by default"): a CA, an identity and
// permissions per role and the observer's, in a folder of mode 0700 under the temporary
// folder; the CA's key is deleted once they are signed, and the folder with the object.
class RunIdentities {
 public:
  RunIdentities(int agents, int domain, SecurityProtection p) {
    char templ[] = "/tmp/uavcov-identities-XXXXXX";
    if (::mkdtemp(templ) == nullptr)
      throw std::runtime_error(std::string("cannot make a folder for this run's identities under /tmp: ") + std::strerror(errno));
    dir_ = templ;
    protection_ = p == SecurityProtection::Sign      ? dds::security::Protection::Sign
                  : p == SecurityProtection::Encrypt ? dds::security::Protection::Encrypt
                                                     : dds::security::Protection::None;
    try {
      dds::security::InitOptions o;
      o.agents = agents;
      o.days = 1;
      o.domain = domain;
      o.protection = protection_;
      dds::security::init(dir_, o);
      std::filesystem::remove(std::filesystem::path(dir_) / "ca.key");
    } catch (...) {
      remove();
      throw;
    }
  }
  ~RunIdentities() { remove(); }
  RunIdentities(const RunIdentities&) = delete;
  RunIdentities& operator=(const RunIdentities&) = delete;
  const std::string& dir() const { return dir_; }
  dds::security::Protection protection() const { return protection_; }

 private:
  void remove() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::string dir_;
  dds::security::Protection protection_ = dds::security::Protection::None;
};
}  // namespace

int run_launch(const Common& common, const LaunchArgs& a) {
  const Scenario s = common.load();  // bad input fails here, before any process starts
  const Algorithm algo = algorithm_of(a, "launch");
  if (algo == Algorithm::Mcq && s.agents.count > kMaxMcqAgentsOneHost)
    throw std::invalid_argument(
        "agents.count = " + std::to_string(s.agents.count) + " with --algo mcq: launch starts every process on this host, " +
        "and MC-Q's ξ exchange gives each agent a query and an answer writer to every other agent; Fast DDS 2.9.1 " +
        "matched them all with at most 50 MC-Q agents on one host, and never with 55 or 60 (docs/architecture.md, " +
        "\"Fleets of more than 10 agents on one host\"): use at most " + std::to_string(kMaxMcqAgentsOneHost) +
        " agents, or --algo miq, which exchanges nothing (up to " + std::to_string(kMaxAgentsOneHost) + ")");
  // Folders a finished run will write to are checked now, not after the run.
  if (!a.out.empty()) check_writable_folder(a.out, "--out");
  if (!a.save.empty()) check_writable_folder(a.save, "--save");
  // The recording's path: checked now by writing its start (a folder, no permission, a full
  // disk), before any process starts; the recorder process writes it again.
  if (!a.record.empty()) {
    Common probe_c = common;
    { rec::Recording probe(a.record, s, run_info(probe_c, s, "fleet", a.algo, command_line())); }
    std::error_code ec;
    if (std::filesystem::is_regular_file(a.record, ec)) std::filesystem::remove(a.record, ec);
  }
  if (!a.load.empty()) read_checkpoint(a.load, algo, s);
  if (!a.resume.empty()) {
    if (!a.train) throw std::invalid_argument("--resume: only with --train");
    if (!a.load.empty()) throw std::invalid_argument("--resume: give --resume or --load, not both");
    check_writable_folder(a.resume, "--resume");
    read_checkpoint(a.resume, algo, s);
  }
  const std::string save = a.save.empty() ? a.resume : a.save;
  if (a.checkpoint_every > 0 && save.empty()) throw std::invalid_argument("--checkpoint-every: needs --save or --resume");
  const ProcessSchedule schedule(s);
  const auto wraps = parse_wraps(a.wrap, s.agents.count);
  if (a.domain >= 0 && !dds::lock_domain(a.domain))
    throw dds::ContractError("--domain " + std::to_string(a.domain) + ": another uavcov run on this host holds it (/tmp/uavcov-domain-" +
                             std::to_string(a.domain) + ".lock)");
  const int domain = a.domain >= 0 ? a.domain : dds::reserve_domain();
  // Secure by default (docs/security.md): without a folder of the user's, the run makes its
  // own identities, a throw-away CA whose key is deleted at once, for this domain and a day,
  // in a folder only this user can read, removed with the run whatever way it ends.
  std::unique_ptr<RunIdentities> identities;
  const auto t_launch = std::chrono::steady_clock::now();  // start-up: from here to the run's start
  const auto t_identities = t_launch;
  if (s.network.security_enabled && s.network.security.empty())
    identities = std::make_unique<RunIdentities>(s.agents.count, domain, s.network.protection);
  const double identities_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_identities).count();
  const std::string security_dir = identities ? identities->dir() : s.network.security;
  // Every process's security files, before any process starts: a set-up error is bad input
  // (exit 2, one line), not a fleet that fails after a wait.
  if (s.network.security_enabled) {
    dds::security::check(security_dir, "world", domain);
    dds::security::check(security_dir, "coordinator", domain);
    for (int i = 0; i < s.agents.count; ++i) dds::security::check(security_dir, dds::security::agent_identity(i), domain);
  } else {
    spdlog::warn("security.enabled: false: anyone on domain {} can join this fleet or forge its samples; what the fleet "
                 "detects ends the run, and the result says it was made so",
                 domain);
  }
  const std::string exe = self_exe();
  // Each process logs to a file of its own: DIR/logs with --out, else a folder removed when
  // launch returns: after a run that succeeded, one that was interrupted, or bad input before
  // any process logged; kept, and named, after a run that failed.
  const std::string logs = !a.out.empty() ? a.out + "/logs" : "/tmp/uavcov-launch-" + std::to_string(::getpid()) + "/logs";
  std::filesystem::create_directories(logs);
  struct TemporaryLogs {
    std::string dir;  // "" with --out
    bool keep = false;
    ~TemporaryLogs() {
      if (dir.empty()) return;
      std::error_code ec;
      // An error on its way out that named a log keeps the folder (anything launch throws
      // after processes started names its log); an empty folder goes in any case.
      const bool logged = std::filesystem::directory_iterator(dir + "/logs", ec) != std::filesystem::directory_iterator();
      if ((keep || (std::uncaught_exceptions() > 0 && logged)) && !proc::stop_requested()) {
        std::fprintf(stderr, "uavcov launch: the processes' logs are kept in %s/logs\n", dir.c_str());
        return;
      }
      std::filesystem::remove_all(dir, ec);
    }
  } temporary_logs{a.out.empty() ? std::filesystem::path(logs).parent_path().string() : std::string()};
  std::vector<std::string> shared;
  if (!common.scenario.empty()) shared.insert(shared.end(), {"--scenario", common.scenario});
  for (const auto& set : common.sets) shared.insert(shared.end(), {"--set", set});
  if (identities) {
    shared.insert(shared.end(), {"--set", "security.dir=" + security_dir});
    spdlog::info("DDS Security with this run's own identities ({}) in {}; a recorder or viewer may join as 'observer'",
                 dds::security::protection_name(identities->protection()), security_dir);
  }
  if (!common.seed.empty()) shared.insert(shared.end(), {"--seed", common.seed});
  shared.insert(shared.end(), {"--domain", std::to_string(domain)});
  shared.insert(shared.end(), {"--log-level", common.log.level.empty() ? "info" : common.log.level});
  if (a.checkpoint_every > 0) shared.insert(shared.end(), {"--set", "training.checkpoint_every=" + std::to_string(a.checkpoint_every)});
  // Fast DDS 2.9.1: a restarted process's shared-memory reader may match and yet receive
  // nothing (docs/dds-notes.md 3; seen here in about a third of MC-Q restarts). A fleet with
  // scripted restarts runs over UDP only.
  bool restarts = false;
  for (const ProcessFault& f : s.faults.processes) restarts = restarts || f.kind == ProcessFaultKind::Restart;
  if (restarts && s.network.transport == Transport::ShmUdp) {
    spdlog::info("faults.processes restarts an agent: the fleet runs over UDP only (network.transport=udp)");
    shared.insert(shared.end(), {"--set", "network.transport=udp"});
  }
  if (s.network.transport == Transport::ShmUdp) dds::clean_shared_memory();
  // Above kMaxAgentsSimpleDiscovery agents the fleet gets a discovery server of its own, new
  // for this run (one reused across runs lost some: docs/architecture.md): Fast DDS 2.9.1's
  // simple discovery aborts above 30 participants on one host in PDP.cpp:1140
  // (eProsima/Fast-DDS#4188; docs/dds-notes.md 12), and above 10 its announcements cost more than
  // the fleet's traffic.
  // Each role has a participant id of its own, and the ports of one domain hold 120 of them
  // (docs/architecture.md): 118 agents with the world and the coordinator. A server of the
  // user's own is no way around that: the ports stay the same.
  if (s.agents.count > kMaxAgentsOneHost)
    throw std::invalid_argument(
        "agents.count = " + std::to_string(s.agents.count) + ": launch starts every process on this host, and one " +
        "host's ports of a DDS domain hold " + std::to_string(kMaxAgentsOneHost) +
        " agents besides the world and the coordinator (docs/architecture.md, \"Fleets of more than 10 agents on one "
        "host\"); spread the roles over several hosts (docs/architecture.md, \"100 agent processes on three hosts\"; "
        "tests/netns_fleet100.sh shows how)");
  std::shared_ptr<void> server;  // a discovery server of this run's own, stopped with it
  bool waves = false;  // agents started kAgentWave at a time
  // A secured fleet's server authenticates as discovery-server (its profile in the folder),
  // only at the default level: Fast DDS 2.9.1 through a discovery server aborts with signed
  // RTPS messages (SecurityManager.cpp:2272, receiving_list.size() > 0: 8 of 8 launches) and
  // never matches with encrypted discovery (4 of 4); those fleets keep simple discovery.
  std::string profile;
  dds::security::Protection level = dds::security::Protection::None;
  if (s.network.security_enabled) {
    level = identities ? identities->protection() : dds::security::check(security_dir, "coordinator", domain).protection;
    profile = (std::filesystem::path(security_dir) / dds::security::kDiscoveryServerProfile).string();
    if (!std::filesystem::exists(profile) || level != dds::security::Protection::None) profile.clear();
  }
  const int simple_max =
      s.network.security_enabled && profile.empty() ? kMaxAgentsSimpleDiscoveryNoServerIdentity : kMaxAgentsSimpleDiscovery;
  const std::string why_simple =
      level != dds::security::Protection::None
          ? std::string("a ") + (level == dds::security::Protection::Sign ? "signed" : "encrypted") +
                " fleet cannot use a discovery server with Fast DDS 2.9.1 (docs/security.md)"
          : security_dir + " has no " + dds::security::kDiscoveryServerProfile +
                " (make the folder again with uavcov security init for a discovery server of the run's own)";
  if (s.network.security_enabled && profile.empty() && s.agents.count > kMaxAgentsSimpleDiscovery)
    spdlog::info("{}: simple discovery up to {} agents", why_simple, simple_max);
  // A secured fleet always: with simple discovery every pair of its processes handshakes,
  // and Fast DDS 2.9.1's handshakes hung (docs/security.md, "A handshake that hangs") in 5 of 7
  // secured launches of 10 agents here, one of them failing after 30 s; through a server of
  // its own, 0 of 14 launches of 3 and 10 agents (2026-12-22).
  const bool secured_server = s.network.security_enabled && !profile.empty();
  // launch --record's recorder is one more participant: a plain fleet of 10 agents and a
  // recorder with simple discovery aborted in Fast DDS 2.9.1's PDP.cpp:1140 (docs/dds-notes.md
  // 12) in 2 of 2 fresh-clone CI runs of bench --dds.
  const int participants_over = s.agents.count + (a.record.empty() ? 0 : 1) + (a.view >= 0 ? 1 : 0);
  if ((participants_over > simple_max || secured_server) && s.network.discovery_server.empty()) {
    if (s.network.security_enabled && profile.empty())
      throw std::invalid_argument("agents.count = " + std::to_string(s.agents.count) +
                                  " with DDS Security: a fleet this large needs a discovery server, and " + why_simple);
    std::string where;
    server = start_local_discovery_server(
        secured_server ? std::string("a secured fleet")
                       : "agents.count = " + std::to_string(s.agents.count) + " > " + std::to_string(simple_max),
        where, profile);
    if (s.agents.count <= simple_max && participants_over > simple_max && !secured_server)
      spdlog::info("agents.count = {} and a recorder: a discovery server of this run's own on {} (with simple "
                   "discovery Fast DDS 2.9.1 aborted)",
                   s.agents.count, where);
    else if (s.agents.count > simple_max)
      spdlog::info("agents.count = {} > {}: a discovery server of this run's own on {} ({})", s.agents.count, simple_max,
                   where,
                   s.agents.count > kMaxAgentsAtOnce
                       ? "Fast DDS 2.9.1's simple discovery aborts with this many processes on one host"
                       : "simple discovery's lease announcements would cost more than the fleet's own traffic");
    else
      spdlog::info("a discovery server of this run's own on {} (a secured fleet: its processes handshake only with "
                   "those they exchange data with)",
                   where);
    shared.insert(shared.end(), {"--set", "network.discovery_server=" + where});
    // The discovery server stops matching when ~100 participants register at the same
    // instant (eProsima/Fast-DDS#5767; here 100 agents at once never all joined): above 30
    // the agents start in waves, and the processes wait that much longer for each other.
    waves = s.agents.count > kMaxAgentsAtOnce;
    if (waves) {
      const double pauses = std::ceil(static_cast<double>(s.agents.count) / kAgentWave) + 1;
      shared.insert(shared.end(), {"--set", "network.discovery_timeout=" +
                                                std::to_string(s.network.discovery_timeout + pauses * kAgentWaveGap)});
    }
  }

  // launch --record: a recorder of its own, started first, which every process waits to have
  // matched (network.observers) so that it misses no sample of the run.
  if (!a.record.empty()) shared.insert(shared.end(), {"--set", "network.observers=1"});
  Child recorder;
  std::string recorder_out;
  nlohmann::json recording;
  auto read_recorder = [&] {
    if (recorder.out_fd < 0) return;
    char buf[4096];
    for (ssize_t n; (n = ::read(recorder.out_fd, buf, sizeof buf)) > 0;) recorder_out.append(buf, static_cast<std::size_t>(n));
  };
  auto recorder_line = [&](const char* key) {
    std::istringstream in(recorder_out);
    nlohmann::json found;
    for (std::string l; std::getline(in, l);) {
      try {
        auto j = nlohmann::json::parse(l);
        if (j.contains(key)) found = j;
      } catch (const std::exception&) {
      }
    }
    return found;
  };
  auto last_log_line = [](const std::string& file) {
    std::ifstream in(file);
    std::string l, last;
    while (std::getline(in, l))
      if (!l.empty()) last = l;
    return last;
  };
  // The recorder ends by itself once it has seen the run's end (within 5 s of it), then
  // writes the final file (FILE.part, renamed over the spool when done): launch waits as long
  // as that file grows, and stops the recorder only when it stalls for 30 s (or on `stop`: an
  // interrupted or failed run, whose spool is the recording). A long run's final file takes
  // long (400 episodes of 3 agents: about 10 s here); it was killed after 5 s before.
  auto end_recorder = [&](bool stop) {
    if (recorder.pid < 0 || recorder.exited) return;
    auto until = std::chrono::steady_clock::now() + std::chrono::seconds(stop ? 0 : 5);
    bool said = false;  // the recorder said it is writing its final file, `part`
    std::string part;
    std::uintmax_t part_size = 0;
    while (!recorder.exited) {
      read_recorder();
      if (::waitpid(recorder.pid, &recorder.status, WNOHANG) == recorder.pid) {
        recorder.exited = true;
        break;
      }
      if (!stop && !proc::stop_requested()) {
        if (!said) {
          const nlohmann::json closing = recorder_line("closing");
          if (!closing.is_null()) {
            spdlog::info("writing the recording's final file ({:.1f} MB of spool)", closing.value("spool_bytes", 0.0) / 1e6);
            said = true;
            part = closing.value("part", a.record + ".part");
            until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
          }
        }
        std::error_code ec;
        const std::uintmax_t size = said ? std::filesystem::file_size(part, ec) : 0;
        if (said && !ec && size != part_size) {
          part_size = size;
          until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
        }
      }
      if (std::chrono::steady_clock::now() > until || (proc::stop_requested() && !stop)) {
        if (!stop && !proc::stop_requested())
          spdlog::warn(said ? "the recorder's final file did not grow for 30 s: the recorder is stopped (its spool is the recording)"
                            : "the recorder did not end within 5 s of the run: stopped (its spool is the recording)");
        std::vector<Child> one = {recorder};
        stop_all(one);
        recorder = one.front();
        std::error_code ec;
        std::filesystem::remove(a.record + ".part", ec);  // a final file half-written: the spool stands
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    read_recorder();
  };
  if (!a.record.empty()) {
    std::vector<std::string> args = {exe, "record", "--out", a.record, "--algo", a.algo, "--json", "--made-by", command_line()};
    args.insert(args.end(), shared.begin(), shared.end());
    args.insert(args.end(), {"--log-file", logs + "/recorder.log"});
    recorder = spawn("recorder", args, true, logs + "/recorder.log", true);
    // Ready once its file is written and its readers are made.
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (recorder_line("ready").is_null()) {
      read_recorder();
      if (::waitpid(recorder.pid, &recorder.status, WNOHANG) == recorder.pid) {
        recorder.exited = true;
        throw std::invalid_argument("launch --record: the recorder ended before the run (" + describe(recorder.status) +
                                    "): " + last_log_line(logs + "/recorder.log"));
      }
      if (std::chrono::steady_clock::now() > until) {
        end_recorder(true);
        throw dds::DdsError("launch --record: the recorder was not ready within 20 s (its log: " + logs + "/recorder.log)");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    spdlog::info("recording to {} (pid {})", a.record, recorder.pid);
  }

  // launch --view: a viewer of its own (uavcov view --domain, as 'observer' under DDS
  // Security). The fleet does not wait for it (a viewer changes nothing and may come late);
  // it stops with the run.
  Child viewer;
  std::string viewer_url;
  auto end_viewer = [&] {
    if (viewer.pid < 0 || viewer.exited) return;
    std::vector<Child> one = {viewer};
    stop_all(one);
    viewer = one.front();
  };
  if (a.view >= 0) {
    std::vector<std::string> args = {exe, "view", "--port", std::to_string(a.view), "--json"};
    args.insert(args.end(), shared.begin(), shared.end());
    args.insert(args.end(), {"--log-file", logs + "/viewer.log"});
    viewer = spawn("viewer", args, true, logs + "/viewer.log", true);
    std::string said, &url = viewer_url;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (url.empty()) {
      char buf[4096];
      for (ssize_t n; (n = ::read(viewer.out_fd, buf, sizeof buf)) > 0;) said.append(buf, static_cast<std::size_t>(n));
      const auto j = nlohmann::json::parse(said.substr(0, said.find('\n')), nullptr, false);
      if (said.find('\n') != std::string::npos && j.is_object() && j.contains("url")) {
        url = j["url"];
        break;
      }
      if (::waitpid(viewer.pid, &viewer.status, WNOHANG) == viewer.pid) {
        viewer.exited = true;
        end_recorder(true);
        throw std::invalid_argument("launch --view: the viewer ended before the run (" + describe(viewer.status) +
                                    "): " + last_log_line(logs + "/viewer.log"));
      }
      if (std::chrono::steady_clock::now() > until) {
        end_viewer();
        end_recorder(true);
        throw dds::DdsError("launch --view: the viewer was not serving within 20 s (its log: " + logs + "/viewer.log)");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    spdlog::info("watch the run at {} (viewer pid {})", url, viewer.pid);
    std::fprintf(stderr, "uavcov launch: watch the run at %s\n", url.c_str());
  }

  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Child> children;
  std::vector<Child> gone;  // agent processes that died and were started again
  // --wrap ROLE=COMMAND: that role's processes run under COMMAND (a profiler, a debugger; the
  // fleet's tests give their roles binary): COMMAND's words, then the role's command line.
  // `file`: "world", "coordinator", "agent-<i>"; agent-<i> before agent.
  auto wrapper = [&](const std::string& file) {
    std::vector<std::string> words;
    for (const auto& [role, cmd] : wraps)
      if (role == file) return cmd;
    for (const auto& [role, cmd] : wraps)
      if (role == "agent" && file.rfind("agent-", 0) == 0) words = cmd;
    return words;
  };
  auto command = [&](const std::string& file, std::vector<std::string> head) {
    head.insert(head.begin(), exe);
    const std::vector<std::string> w = wrapper(file.substr(0, file.find("-restart")));
    head.insert(head.begin(), w.begin(), w.end());
    head.insert(head.end(), shared.begin(), shared.end());
    head.insert(head.end(), {"--log-file", logs + "/" + file + ".log", "--exit-record", logs + "/" + file + ".exit.json"});
    return head;
  };
  auto start = [&](const std::string& role, const std::string& file, std::vector<std::string> head, bool capture) {
    children.push_back(spawn(role, command(file, head), capture, logs + "/" + file + ".log"));
  };
  // A restarted agent starts with an empty table, as in-process (Team::restart).
  auto agent_args = [&](int i, bool fresh) {
    std::vector<std::string> agent = {"agent", "--id", std::to_string(i), "--algo", a.algo};
    if (!save.empty()) agent.insert(agent.end(), {"--save", save});
    if (!fresh && !a.load.empty()) agent.insert(agent.end(), {"--load", a.load});
    if (!fresh && !a.resume.empty()) agent.insert(agent.end(), {"--load", a.resume});
    return agent;
  };
  // A training's progress: from the coordinator's JSON lines, on the terminal or in the log.
  const bool show_progress = a.train;
  std::chrono::steady_clock::time_point coordinator_started{};
  try {
    auto pause = [&] {
      if (waves) std::this_thread::sleep_for(std::chrono::duration<double>(kAgentWaveGap));
    };
    std::vector<std::string> world_args = {"world"};
    if (!a.out.empty()) world_args.insert(world_args.end(), {"--out", a.out + "/episodes"});
    start("world", "world", world_args, false);
    pause();
    std::vector<std::string> coord = {"coordinator", "--json", "--algo", a.algo, "--episodes", std::to_string(a.episodes)};
    if (a.train) coord.push_back("--train");
    if (show_progress) coord.push_back("--progress-json");
    if (a.train_episodes > 0) coord.insert(coord.end(), {"--train-episodes", std::to_string(a.train_episodes)});
    if (!save.empty()) coord.insert(coord.end(), {"--save", save});
    if (!a.resume.empty()) coord.insert(coord.end(), {"--resume", a.resume});
    coordinator_started = std::chrono::steady_clock::now();
    start("coordinator", "coordinator", coord, true);
    pause();
    for (int i = 0; i < s.agents.count; ++i) {
      if (i > 0 && i % kAgentWave == 0) pause();
      start("agent " + std::to_string(i), "agent-" + std::to_string(i), agent_args(i, false), false);
    }
  } catch (...) {
    stop_all(children);
    end_recorder(true);
    end_viewer();
    throw;
  }
  spdlog::info("domain {}: {} processes started; logs in {}", domain, children.size(), logs);

  std::string out, result_line;
  ProgressLine line(std::string(a.algo) + " fleet", show_progress ? progress_mode() : ProgressMode::Off);
  auto take_output = [&] {
    char buf[65536];
    for (ssize_t n; (n = ::read(children[1].out_fd, buf, sizeof buf)) > 0;) out.append(buf, static_cast<std::size_t>(n));
    for (std::size_t nl; (nl = out.find('\n')) != std::string::npos;) {
      const std::string l = out.substr(0, nl);
      out.erase(0, nl + 1);
      if (l.rfind("{\"progress\":", 0) == 0) {
        const auto p = nlohmann::json::parse(l)["progress"];
        TrainProgress tp;
        tp.episode = p["episode"];
        tp.T = p["T"];
        tp.T_best = p["T_best"];
        line.update(tp, p["total"]);
      } else if (!l.empty()) {
        result_line = l;
      }
    }
  };
  int failed = -1;
  ShmTracker shm;
  auto last_sample = std::chrono::steady_clock::now() - std::chrono::hours(1);
  auto sample = [&] {
    // Often while the processes make their endpoints, then once a second.
    const auto now = std::chrono::steady_clock::now();
    const auto every = now - t0 < std::chrono::seconds(5) ? std::chrono::milliseconds(100) : std::chrono::milliseconds(1000);
    if (now - last_sample < every) return;
    last_sample = now;
    for (const Child& c : children)
      if (!c.exited) shm.sample(c.pid);
  };
  auto release_shm = [&] {
    if (const int n = shm.release(); n > 0) spdlog::info("removed {} shared-memory files the stopped processes left", n);
  };
  std::vector<int> respawns(static_cast<std::size_t>(s.agents.count), 0);
  std::chrono::steady_clock::time_point done_at{};  // the world and the coordinator ended well
  std::chrono::steady_clock::time_point coordinator_done_at{};  // the coordinator ended well
  while (!proc::stop_requested()) {
    take_output();
    sample();
    bool all = true;
    for (std::size_t k = 0; k < children.size(); ++k) {
      Child& c = children[k];
      if (c.exited) continue;
      if (::waitpid(c.pid, &c.status, WNOHANG) == c.pid) {
        c.exited = true;
        const bool ok = WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0;
        // Bad input (exit 2: a contract, a file) is the fleet's, not a UAV lost in flight.
        const bool bad_input = WIFEXITED(c.status) && WEXITSTATUS(c.status) == proc::kExitBadInput;
        if (k >= 2 && !ok && !bad_input && done_at == std::chrono::steady_clock::time_point{}) {
          // A UAV process that dies does not end the run: the world loses the UAV and the
          // episode goes on (docs/faults.md). A scripted restart starts a new process, which
          // rejoins at its episode.
          const int id = static_cast<int>(k) - 2;
          const bool scripted = record_text(exit_record_of(c), "cause") == "scripted-kill";
          if (scripted)
            spdlog::info("{} (pid {}) ended itself as the fault script says", c.role, c.pid);
          else
            spdlog::warn("{} (pid {}) {}: the world carries on without it", c.role, c.pid, describe(c.status));
          int restarts = 0;
          for (const ProcessFault& f : s.faults.processes)
            restarts += f.role == FaultRole::Agent && f.agent == id && f.kind == ProcessFaultKind::Restart;
          if (scripted && respawns[static_cast<std::size_t>(id)] < restarts) {
            ++respawns[static_cast<std::size_t>(id)];
            gone.push_back(c);
            const std::string file = "agent-" + std::to_string(id) + "-restart" + std::to_string(respawns[static_cast<std::size_t>(id)]);
            children[k] = spawn(c.role, command(file, agent_args(id, true)), false, logs + "/" + file + ".log");
            spdlog::info("{} started again (pid {}) for its scripted restart", c.role, children[k].pid);
            all = false;
            continue;
          }
        } else if (!ok && failed < 0) {
          failed = static_cast<int>(k);
        }
      }
      all = all && c.exited;
    }
    if (failed >= 0 || all) break;
    // The coordinator is done (it has the result): a world that cannot end is stopped after
    // ten seconds. Fast DDS 2.9.1 can hang deleting a participant of a large fleet: once in
    // about 40 launches of 40 agents the world logged "run over" and never exited.
    if (children[1].exited && !children[0].exited) {
      const auto now = std::chrono::steady_clock::now();
      if (coordinator_done_at == std::chrono::steady_clock::time_point{}) coordinator_done_at = now;
      if (now - coordinator_done_at > std::chrono::seconds(10)) {
        spdlog::warn("{} (pid {}) still runs 10 s after the coordinator ended the run: stopped", children[0].role,
                     children[0].pid);
        stop_all(children);
        break;
      }
    }
    // The world and the coordinator are done: an agent that cannot end (stopped, stalled) is
    // stopped after two seconds.
    if (children[0].exited && children[1].exited) {
      const auto now = std::chrono::steady_clock::now();
      if (done_at == std::chrono::steady_clock::time_point{}) done_at = now;
      if (now - done_at > std::chrono::seconds(2)) {
        for (std::size_t k = 2; k < children.size(); ++k)
          if (!children[k].exited) spdlog::warn("{} (pid {}) still runs after the run ended: stopped", children[k].role, children[k].pid);
        stop_all(children);
        break;
      }
    }
    // Often while the processes start and stop, then ten times a second: each look is a wake-up
    // and a waitpid per child, and the fleet shares the host's cores.
    std::this_thread::sleep_for(std::chrono::milliseconds(
        std::chrono::steady_clock::now() - t0 < std::chrono::seconds(3) || done_at != std::chrono::steady_clock::time_point{} ? 20 : 100));
  }
  take_output();
  if (!out.empty()) result_line = out;
  if (proc::stop_requested() || failed >= 0) {
    for (const Child& c : children)
      if (!c.exited) shm.sample(c.pid);
    const std::string why = failed >= 0 ? blame(children, children[static_cast<std::size_t>(failed)]) : std::string();
    stop_all(children);
    end_recorder(true);
    end_viewer();
    if (!a.record.empty()) std::fprintf(stderr, "uavcov launch: the recording %s holds the run up to here\n", a.record.c_str());
    if (s.network.transport == Transport::ShmUdp) dds::clean_shared_memory();
    release_shm();
    if (proc::stop_requested()) {
      const int sig = proc::stop_signal();
      std::fprintf(stderr, "uavcov launch: %s; stopped every process\n", sig == SIGINT ? "interrupted" : strsignal(sig));
      return 128 + sig;
    }
    std::fprintf(stderr, "uavcov launch: error: %s; stopped the other processes (logs in %s)\n", why.c_str(), logs.c_str());
    temporary_logs.keep = true;
    const Child& f = children[static_cast<std::size_t>(failed)];
    return WIFEXITED(f.status) && WEXITSTATUS(f.status) == proc::kExitBadInput ? proc::kExitBadInput : proc::kExitFailed;
  }
  end_recorder(false);
  // The viewer's page hears of the run's end (it takes its samples every 20 ms) before it
  // stops; what it showed goes into the result (a viewer that saw nothing is said so).
  nlohmann::json view_seen;
  if (viewer.pid > 0 && !viewer.exited) {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    view_seen = {{"url", viewer_url}};
    httplib::Client client(viewer_url.substr(0, viewer_url.size() - 1));
    client.set_read_timeout(5, 0);
    const auto got = client.Get("/api/state");
    const auto st = got && got->status == 200 ? nlohmann::json::parse(got->body, nullptr, false) : nlohmann::json();
    if (st.is_object()) {
      view_seen["frames"] = st.value("frames", 0);
      view_seen["episodes"] = st["episodes"].size();
      view_seen["refused"] = st["refused"];
    } else {
      view_seen["error"] = "the viewer did not answer at its address";
    }
  }
  end_viewer();
  if (s.network.transport == Transport::ShmUdp) dds::clean_shared_memory();
  release_shm();
  if (!a.record.empty()) {
    recording = recorder_line("messages");
    if (recording.is_null())
      recording = {{"file", a.record}, {"ok", false},
                   {"error", "the recorder " + describe(recorder.status) + ": " + last_log_line(logs + "/recorder.log")}};
    if (!recording.value("ok", false)) {
      std::fprintf(stderr, "uavcov launch: the recording is incomplete: %s (the run's result is kept)\n",
                   recording.value("error", std::string("see ") + logs + "/recorder.log").c_str());
      temporary_logs.keep = true;
    }
  }
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(result_line);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uavcov launch: error: the coordinator printed no result (%s; logs in %s)\n", e.what(),
                 logs.c_str());
    temporary_logs.keep = true;
    return proc::kExitFailed;
  }
  nlohmann::json procs = nlohmann::json::array();
  const std::string host = hostname();
  for (std::size_t k = 0; k < children.size(); ++k) {
    nlohmann::json p = {{"role", k < 2 ? children[k].role : "agent"}, {"pid", children[k].pid}, {"host", host},
                        {"log", children[k].log}, {"ended", describe(children[k].status)}};
    if (k >= 2) p["id"] = static_cast<int>(k) - 2;
    if (const auto r = exit_record_of(children[k]); !r.is_null()) p["exit"] = r;
    procs.push_back(p);
  }
  for (const Child& c : gone) {
    nlohmann::json p = {{"role", "agent"}, {"id", std::stoi(c.role.substr(6))}, {"pid", c.pid}, {"host", host},
                        {"log", c.log}, {"ended", describe(c.status)}};
    if (const auto r = exit_record_of(c); !r.is_null()) p["exit"] = r;
    procs.push_back(p);
  }
  j["processes"] = procs;
  // How the result was made: the coordinator's record, with the user's overrides apart from
  // those launch added for the fleet's sake (its discovery server, UDP for restarts, ...).
  if (j.contains("made") && j["made"].is_object()) {
    // The children's --set values: the user's first, in order, then launch's own.
    std::vector<std::string> added;
    for (std::size_t k = 0; k + 1 < shared.size(); ++k)
      if (shared[k] == "--set") added.push_back(shared[k + 1]);
    added.erase(added.begin(), added.begin() + static_cast<std::ptrdiff_t>(common.sets.size()));
    j["made"]["overrides"] = made(common, s, true)["overrides"];
    j["made"]["added_by_launch"] = added;
  }
  if (identities) j["identities_s"] = identities_s;
  if (!recording.is_null()) j["recording"] = recording;
  if (!view_seen.is_null()) j["view"] = view_seen;
  // The launch's start to the run's: its identities, its discovery server, the processes'
  // start and their discovery (the coordinator's discovery_s, from its own start).
  if (j.contains("discovery_s") && j["discovery_s"].is_number())
    j["startup_s"] = std::chrono::duration<double>(coordinator_started - t_launch).count() + j["discovery_s"].get<double>();
  j["run_wall_s"] = j.value("wall_s", 0.0);
  j["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  int status = proc::kExitOk;
  if (!a.out.empty()) {
    j["files"] = {{"result", a.out + "/result.json"}, {"logs", logs}};
    // The world's files of the untrained and greedy episodes it flew.
    nlohmann::json eps = nlohmann::json::array();
    std::error_code ec;
    for (const auto& d : std::filesystem::directory_iterator(a.out + "/episodes", ec))
      if (d.is_directory() && std::filesystem::exists(d.path() / "episode.json")) eps.push_back(d.path().string());
    std::sort(eps.begin(), eps.end());
    j["files"]["episodes"] = eps;
    try {
      write_file_atomic(a.out + "/result.json", j.dump(2) + "\n");
    } catch (const std::exception& e) {
      // The run is done: its result still reaches stdout.
      std::fprintf(stderr, "uavcov launch: error: %s (the result follows on stdout)\n", e.what());
      std::cout << j.dump() << std::endl;
      return proc::kExitFailed;
    }
  } else {
    for (auto& p : j["processes"]) p.erase("log");  // the folder goes when launch returns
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
  return status;
}

}  // namespace uavcov::cli
