// Scenario configuration: plain structs with the thesis' defaults (Tables 6.1-6.3, §6.1.1),
// loaded from YAML in one place and checked by one validate().
//
// Every key has a dotted name (`area.width`, `motion.c_alpha`, ...). The same table of keys
// serves the YAML loader and the `--set KEY=VALUE` overrides, so both reject the same things
// with the same messages. Errors throw ScenarioError whose what() is one line naming the
// place (file:line:col, or `--set KEY=VALUE`), the key and the offending value.
#pragma once
#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "uavcov/geometry.h"

namespace uavcov {

class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// docs/readings.md 5: how |v_max| enters the motion model.
enum class SpeedLimit { Clamp, None };
// docs/readings.md 6: the argument of the bump function in (3.5).
enum class BumpArgument { Sigma, Literal };
// docs/readings.md 12: which of two neighbours that chose the same next γ point keeps it.
enum class ConflictRule { Closer, LowerId };
// When the step reward (4.6) of an action is looked up on the global map: when the agent
// reaches its target (§3.1: the reward "is received ... when the next target γ-point is
// reached") or when it chooses the action (Algorithm 1's "Calculate r(s', a')").
enum class RewardTiming { Arrival, Choice };
// docs/readings.md 16: how ties between equal Q-values are broken.
enum class TieBreak { LowestAction, HighestAction };

struct AreaConfig {
  double width = 50.0;   // m, the thesis' m (horizontal side)
  double height = 50.0;  // n (vertical side)
};

struct AgentsConfig {
  int count = 3;                          // N
  std::vector<Vec2> initial_positions;    // empty: drawn uniformly from the seed
  double min_start_separation = 1.0;      // m, rejection sampling of random starts
};

struct MotionConfig {
  double dt = 0.5;         // s, time step (§6.1.1)
  double v_max = 1.0;      // m/s, |v_max| (Table 6.1)
  double d = 7.0;          // m, avoidance distance
  double h = 0.1;          // bump function parameter, in (0, 1)
  double c_alpha = 0.5;    // repulsion gain c^α
  double c1_gamma = 0.5;   // PD proportional gain c1^γ
  double c2_gamma = 0.8;   // PD derivative gain c2^γ
  double epsilon = 0.2;    // m, permissible error of the reach test (4.5)
  SpeedLimit speed_limit = SpeedLimit::Clamp;
  BumpArgument bump_argument = BumpArgument::Sigma;
};

// The optional safety layer (docs/model.md; not part of the thesis): off by default, so
// the thesis' reproduction is unchanged.
struct SafetyConfig {
  bool enabled = false;
  double min_separation = 1.0;  // m kept between every pair at every tick
};

struct RewardConfig {
  double r_ref = 64.0;      // maximum episodic reward
  double c_r = 1.0;         // repeat-penalty growth, 0 < c_r < 1 in the text, 1.0 in Table 6.2
  double c1_T = 1.30;       // R(T) is 0 above c1_T * T_min
  double c2_T = 1.07;       // R(T) is r_ref at or below c2_T * T_min
  double diagonal = -0.3;   // reward of a diagonal move onto an uncovered γ point
  double repeat = -0.2;     // base of the repeat penalty -0.2 e^{c_r (k_r - 1)}
  RewardTiming timing = RewardTiming::Arrival;
};

struct EpisodeConfig {
  double init_time = 0.0;       // s added to T (docs/readings.md 10; the thesis mentions 0.3 s)
  double timeout_factor = 1.0;  // an episode stops once T > timeout_factor * N * T_min
};

struct DecisionConfig {
  TieBreak tie_break = TieBreak::LowestAction;
  ConflictRule conflict_rule = ConflictRule::Closer;
};

// MC-Q, Table 6.2 (§5.1).
struct McqConfig {
  double alpha = 1.0;              // learning rate α
  double gamma = 0.8;              // discount γ
  double w = 0.5;                  // cooperative weight w of (5.2)
  int episodes = 8000;             // N_T
  double backprop_below_rc = 40.0; // m: Algorithm 3 back-propagation when r_c < this (docs/readings.md 22)
};

// MI-Q, Table 6.3 (§5.2).
struct MiqConfig {
  double p_start = 1.0;    // P_start
  double p_stop = 0.05;    // P_stop
  double lambda_d = 3e-6;  // λ_d of (5.11), per simulated tick of the whole training
  int episodes = 4000;     // N_T
};

struct TrainingConfig {
  int stop_unchanged = 10;   // stop once T is unchanged for this many episodes (§6.1.1); 0: never
  int checkpoint_every = 0;  // episodes between checkpoints (with --save); 0: only at the end
  // Keep the best policy found (not in the thesis; training.h): the tables after the learning
  // episode of the shortest T are tested greedily too, and the shorter of the two greedy
  // tests, or the untrained episode if shorter still, is the run's trained result.
  bool keep_best = false;
};

// The distributed runtime's network (docs/dds-notes.md). Ignored in-process.
enum class Transport { ShmUdp, Udp };
// security.protection (docs/security.md): none (authentication and access control only), sign
// (every RTPS message authenticated), encrypt (AES-GCM on discovery, metadata and data).
enum class SecurityProtection { None, Sign, Encrypt };
// network.heartbeat_period's default for a fleet of `agents`: 0.05 s per 10 agents, within
// 0.05-0.5 s. Every reliable writer with a sample not yet acknowledged heartbeats once a
// period, and its reader answers each, so a fixed period makes that traffic grow with the
// fleet; at 100 agents it was 1.7 times the fleet's own data (docs/architecture.md).
double auto_heartbeat_period(int agents);

struct NetworkConfig {
  Transport transport = Transport::Udp;  // UDPv4 only, or shared memory + UDPv4 (docs/architecture.md)
  std::string peers;             // comma-separated IPv4 unicast initial peers ("" = multicast)
  std::string discovery_server;  // "IP:PORT" of a Fast DDS discovery server ("" = none)
  // security.enabled: DDS Security, on by default (docs/security.md): launch makes a throw-away
  // CA and identities for each run; a role started by hand needs security.dir (or --insecure).
  bool security_enabled = true;
  std::string security;           // security.dir: the folder of its files ("": launch's own per run)
  // security.protection: what launch's per-run identities protect beyond authentication and
  // access control (a folder of security init says its own).
  SecurityProtection protection = SecurityProtection::None;
  int max_initial_peers = 32;    // participants tried per peer address
  double deadline = 20.0;        // s of wall time to wait for a process before calling it dead
  double liveliness = 1.0;       // s: an agent process unheard this long (its DDS participant lease) is lost
  // s between a reliable writer's heartbeats while samples are unacknowledged; 0 (the key's
  // default): auto_heartbeat_period(agents.count), which load_scenario puts here.
  double heartbeat_period = 0;
  double test_loss = 0.0;        // fraction of RTPS data messages dropped by Fast DDS's test UDP transport
  double discovery_timeout = 30.0;  // s of wall time to wait for every process to appear
  // Observers (a recorder: launch --record) every process's writers must have matched before
  // the process is ready, so that an observer misses no sample of the run.
  int observers = 0;
  // network.pace: a world that keeps to at most this many simulated seconds per second of wall
  // time (someone watching: uavcov view); 0: as fast as it can. No result depends on it.
  double pace = 0.0;
};

// Injected faults (docs/faults.md). Times are simulated seconds of an episode; `episode` is
// the run's episode number (-1: every episode). Episodes are numbered as the coordinator
// numbers them: a training run is the untrained episode 0, learning episodes 1..E and the
// greedy test E + 1; an evaluation of K initial conditions is episodes 0..K-1.
struct FaultWindow {
  double start = 0;                                         // s, first affected time (inclusive)
  double end = std::numeric_limits<double>::infinity();     // s, first unaffected time
  int episode = -1;
  bool covers(int ep, double t) const { return (episode < 0 || episode == ep) && t >= start && t < end; }
};
// One entry of faults.links: exchanges on the link from -> to (-1: every agent) are lost
// with probability `loss` and arrive `delay` seconds late.
struct LinkFault {
  int from = -1, to = -1;
  double loss = 0;
  double delay = 0;
  FaultWindow when;
};
// faults.partitions: no exchange between agents of different groups (an agent in no group
// is in a group of its own).
struct PartitionFault {
  std::vector<std::vector<int>> groups;
  FaultWindow when;
};
enum class FaultRole { Agent, World, Coordinator };
enum class ProcessFaultKind { Kill, Restart, Stall };
// faults.processes: a process dies (SIGKILL itself) at `time` of `episode`, is started again
// for `episode` (restart), or sleeps `seconds` of wall time from `time` of `episode` (stall).
struct ProcessFault {
  FaultRole role = FaultRole::Agent;
  int agent = -1;
  ProcessFaultKind kind = ProcessFaultKind::Kill;
  int episode = 0;
  double time = 0;
  double seconds = 0;
};
// What happens to the γ cells only a lost UAV knew: `recover` (they must be covered again:
// the information went down with it) or `keep` (they stay covered).
enum class LostCells { Recover, Keep };
struct FaultsConfig {
  std::vector<LinkFault> links;
  std::vector<PartitionFault> partitions;
  std::vector<ProcessFault> processes;
  LostCells lost_cells = LostCells::Recover;
  bool any_link_faults() const { return !links.empty() || !partitions.empty(); }
  bool empty() const { return links.empty() && partitions.empty() && processes.empty(); }
};

struct RecordConfig {
  double fine_cell = 0.25;  // m, side of the small squares of the covered-area curve (Fig. 6.2)
  double near_miss = 1.0;   // m, ticks with a pair of agents closer than this are counted
  int every = 1;            // a recording's scene and network channels at every k-th tick (docs/recording.md)
};

struct Scenario {
  std::uint64_t seed = 1;
  AreaConfig area;
  AgentsConfig agents;
  double sensing_radius = 4.5;  // m, r_s
  double comm_radius = 50.0;    // m, r_c
  MotionConfig motion;
  SafetyConfig safety;
  RewardConfig reward;
  EpisodeConfig episode;
  DecisionConfig decision;
  McqConfig mcq;
  MiqConfig miq;
  TrainingConfig training;
  RecordConfig record;
  NetworkConfig network;
  FaultsConfig faults;

  // Where each key was last set: "file:line:col", "--set KEY=VALUE"; absent keys are defaults.
  std::map<std::string, std::string> origin;

  // Throws ScenarioError naming the first violated rule. Called by every loader.
  void validate() const;
};

// Loads a YAML scenario file over the defaults. Does not validate (overrides may follow).
Scenario load_scenario_file(const std::string& path);
// Parses a YAML string (for tests); `name` stands in for the file name in messages.
Scenario load_scenario_string(const std::string& yaml, const std::string& name = "<string>");
// Applies one `KEY=VALUE` override; VALUE is read as YAML (`[[1,2],[3,4]]` works).
void apply_override(Scenario& s, const std::string& assignment);
// Load, apply overrides in order, validate. An empty path means the built-in defaults.
Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides);

// What a key binds, decided per key in the key table (docs/keys.md, column "scope"):
//   World:      the world a run happens in and a Q-table is learned in: in scenario_hash()
//               (Q-table files, checkpoints, results) and in the fleet's contract;
//   Run:        not the world, but a run's result (the seed, the learners' parameters, the
//               training's stop rule, the records' resolutions): in the contract only;
//   Deployment: how and where a run is carried out (network.*, security.*, how often it is
//               checkpointed), never its result: in neither, so processes may differ in it.
enum class KeyScope { World, Run, Deployment };
const char* scope_name(KeyScope s);  // "world", "run", "deployment"

// Every key, its default value, the values it admits, its scope and its meaning, for
// `uavcov keys` and docs. `bounds` is the key's own range ("> 0 and <= 100", or the allowed
// names); rules that tie keys together are in `scenario_rules()`.
struct KeyInfo {
  std::string key;
  std::string default_value;
  std::string bounds;
  std::string doc;
  std::string scope;  // scope_name()
};
std::vector<KeyInfo> scenario_keys();
// The rules validate() checks across keys, one sentence each.
std::vector<std::string> scenario_rules();

// The most simulated ticks an episode may take (its time-out over motion.dt): a scenario
// that would allow more is refused.
constexpr long long kMaxEpisodeTicks = 2'000'000;
// The largest scenario file read.
constexpr std::size_t kMaxScenarioBytes = 1 << 20;

// A decimal count as typed by a user ("0", "42"; no sign, no leading zero, no base prefix):
// false if `text` is not one or does not fit in 64 bits.
bool parse_decimal(const std::string& text, std::uint64_t& out);

// The one parser of network addresses (validate() and the DDS participant both use it):
// network.peers as a list of dotted IPv4 addresses (an empty string: none). Throws
// ScenarioError naming the item that is not one.
std::vector<std::string> parse_peers(const std::string& peers);
// network.discovery_server "a.b.c.d:PORT"; false if it is not that.
bool parse_host_port(const std::string& text, std::string& ip, int& port);

// A stable hash of the world a run happens in: the keys of scope World. Identifies the
// scenario in Q-table files, checkpoints and results.
std::uint64_t scenario_hash(const Scenario& s);
// "key=value" of every key whose scope is not Deployment, in the key table's order: every
// key that can change a result, which every process of a fleet must agree on (the shortest
// decimal that reads back the same double, the choice's name, a list as flow YAML).
std::vector<std::string> contract_values(const Scenario& s);
// Every key of the key table (all scopes) and its value in `s`, as contract_values gives it.
std::vector<std::pair<std::string, std::string>> key_values(const Scenario& s);

}  // namespace uavcov
