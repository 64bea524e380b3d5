#pragma once
#include <memory>
#include <CLI/CLI.hpp>
#include <sys/types.h>
#include <nlohmann/json.hpp>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "uavcov/dds/process.h"
#include "uavcov/dds/seams.h"
#include "uavcov/engine.h"
#include "uavcov/eval.h"
#include "uavcov/training.h"
#include <functional>
#include "uavcov/scenario.h"

namespace uavcov::cli {

// Options every subcommand takes.
struct Common {
  std::string scenario;              // --scenario FILE ("" = built-in paper defaults)
  std::string seed;                  // --seed S (decimal) overrides the scenario's `seed`
  std::vector<std::string> sets;     // --set KEY=VALUE, in order
  bool json = false;                 // --json: one JSON object on stdout
  proc::LogOptions log{"", ""};      // --log-level ("": info for processes, warn otherwise), --log-file
  Scenario load() const;
};
void add_common(CLI::App* app, Common& c);
// How a result was made (its "made" field): the build, the transport ("in-process", or
// "dds/udp", "dds/shm_udp"), DDS Security on or off, the overrides as given (--set, --seed, in
// order), the scenario file and the SHA-256 of its bytes as read (null for the defaults).
nlohmann::json made(const Common& c, const Scenario& s, bool over_dds);
// The SHA-256 of `bytes`, as "sha256:<hex>".
std::string sha256_text(const std::string& bytes);
// A decimal count: no sign, no leading zero, no base prefix (seed and initial-condition
// numbers typed by a user).
extern const CLI::Validator kDecimal;

struct TrainArgs {
  std::string algo = "miq";
  std::uint64_t init = 0;
  int episodes = 0;  // 0: the scenario's mcq.episodes / miq.episodes
  std::string save, load, resume;
  std::string out;  // DIR/untrained and DIR/trained episode files
  std::string record;  // FILE.mcap: every episode's samples
};

struct LaunchArgs {
  std::string algo = "miq";
  int episodes = 1;        // untrained episodes from that many initial conditions
  bool train = false;      // untrained, training, greedy test
  int train_episodes = 0;  // 0: N_T of the scenario
  int domain = -1;         // -1: a fresh one from the lock files
  std::string out;         // DIR/result.json and DIR/logs/
  std::string save, load;  // checkpoint folders (agents' tables, coordinator's training.json)
  std::string resume;      // continue the checkpoint in this folder (and save there)
  int checkpoint_every = 0;  // --checkpoint-every K: training.checkpoint_every
  bool progress_json = false;  // coordinator: progress as JSON lines on stdout (for launch)
  std::vector<std::string> wrap;  // launch --wrap ROLE=COMMAND: run that role's processes under COMMAND
  std::string record;             // launch --record FILE.mcap
  int view = -1;                  // launch --view PORT: a viewer of the run on that port (0: any free one); -1: none
};
// The process roles; `seams`: what a test puts between a role and its transport (seams.h).
int run_world_role(const Common& c, int domain, const dds::Seams& seams, const std::string& out = "");
// `untrained`: the policy of the agent's untrained episodes (empty: the algorithm's own).
int run_agent_role(const Common& c, int domain, int id, const LaunchArgs& a, const dds::Seams& seams,
                   const std::function<std::unique_ptr<Policy>(const Scenario&, const Grid&, int)>& untrained = {});
int run_coordinator_role(const Common& c, int domain, const LaunchArgs& a, const dds::Seams& seams);
int run_launch(const Common& c, const LaunchArgs& a);
// A Fast DDS discovery server of this process's own on a free port of 127.0.0.1, stopped
// (and its shared-memory files removed) when the last copy of the handle goes; `where`
// gets its IP:PORT. `what` names who needs it in the error when fast-discovery-server is
// missing.
// `profile`: an XML profile for it (-x; a secured fleet's: security init's discovery-server.xml).
std::shared_ptr<void> start_local_discovery_server(const std::string& what, std::string& where,
                                                   const std::string& profile = "");
// Above this many agents launch gives a fleet on one host a discovery server of its own.
constexpr int kMaxAgentsSimpleDiscovery = 10;
// Above 30 agents, with a discovery server of the launch's own, agents start kAgentWave at a
// time, one wave every kAgentWaveGap seconds (so do bench --dds's bare fleet's pongs).
constexpr int kMaxAgentsAtOnce = 30;
constexpr int kAgentWave = 10;
constexpr double kAgentWaveGap = 1.5;
// `id` >= 0: a pong of bench --dds's bare fleet (its own topics, answers on the listener
// with a GammaDecision of a `words`-word map).
int run_pong(const Common& c, int domain, int id, int words);
// The asking side of bench --dds's bare fleet of `agents` pongs, in a process of its own:
// `requests` per round on average, `rounds` rounds; each a DecisionRequest with
// `neighbours` neighbours' maps of `words` words on average, as the fleet's world wrote;
// prints one JSON line.
struct BareFleetArgs {
  int agents = 0;
  double requests = 1;
  int rounds = 3000;
  double neighbours = 0;
  int words = 1;
};
int run_bare_fleet(const Common& c, int domain, const BareFleetArgs& a);
// The path of the running uavcov binary (to start the process roles).
std::string self_exe();
// A uavcov process started by this one (launch's roles, bench --dds's pongs).
struct Child {
  std::string role;  // "world", "coordinator", "agent 2"
  std::string log;   // its log file
  pid_t pid = -1;
  int out_fd = -1;   // the coordinator's stdout
  bool exited = false;
  int status = 0;
};
// Starts `args` (args[0] the binary) in a process group of its own that gets SIGTERM when
// this process dies; stdout to a pipe (`capture`: Child::out_fd, non-blocking) or to
// /dev/null; stderr to the file `log` (`stderr_to_log`, truncated) or this process's.
Child spawn(const std::string& role, const std::vector<std::string>& args, bool capture, const std::string& log,
            bool stderr_to_log = false);
// SIGTERM to every child still running (each stops cleanly: entities deleted, shared
// memory released); SIGKILL to any still there after 3 s.
void stop_all(std::vector<Child>& children);
// `turns`: how many times the fleets of up to 30 agents, their bare fleets and a round trip
// before each run in turn (the goals' medians).
int run_bench_dds(const Common& c, int episodes, std::vector<int> agents, int turns);

int run_train(const Common& c, const TrainArgs& a);
int run_eval_trained(const Common& c, const std::string& algo, int inits, int episodes);
int run_episode(const Common& c, const std::string& algo, std::uint64_t init, const std::string& out_dir,
                const std::string& record = "");
int run_eval(const Common& c, const std::string& algo, int inits);
// What `episode --json`, `eval --json`, `train --json` and `eval --trained --json` print, for
// the CLI and the Python module alike (tools/python): one episode flown from initial
// condition `init`; an evaluation; a training (its untrained episode, result and team);
// per-initial-condition trainings (`progress` after each, may be empty).
nlohmann::json episode_report(const Common& c, const Scenario& s, Algorithm algo, std::uint64_t init, const EpisodeResult& r,
                              const Grid& g);
nlohmann::json eval_report(const Common& c, const Scenario& s, Algorithm algo, const EvalResult& e);
nlohmann::json train_report(const Common& c, const Scenario& s, Algorithm algo, std::uint64_t init, const EpisodeResult& untrained,
                            const TrainResult& r, const Team& team, double wall_s);
nlohmann::json eval_trained_report(const Common& c, const Scenario& s, Algorithm algo, int inits, int episodes,
                                   const std::function<void(int done, double T, double T_best)>& progress);
int run_keys(bool json, bool markdown);
// `uavcov compare`: paired statistics over the initial conditions batch folders share.
struct CompareArgs {
  std::vector<std::string> sides;  // DIR[:KEY=VALUE,...], one or two
  std::vector<std::string> by;     // keys the comparison is grouped by
  std::string against;             // one folder: the method every other one is compared with
  bool json = false, markdown = false;
  int resamples = 10000;
};
int run_compare(const Common& c, const CompareArgs& a);
// The comparison as JSON ({comparisons, builds, unchecked_rows, resamples, by}), and as the
// text or Markdown table compare prints (batch's `compare:` writes both into its folder).
nlohmann::json compare_report(const CompareArgs& a);
// A selection "KEY=VALUE,..." as its pairs; throws std::invalid_argument naming `what` and the item.
std::vector<std::pair<std::string, std::string>> parse_selection(const std::string& text, const std::string& what);
std::string compare_text(const nlohmann::json& report, bool markdown);
// The topic table (idl/include/uavcov/dds/topics.h), as text, JSON or docs/topics.md.
int run_topics(bool json, bool markdown);
int run_bench(const Common& c, double seconds);

}  // namespace uavcov::cli
