// Training (§6.1.1): episodes from a fixed initial condition until N_T episodes or until T
// has been the same for `training.stop_unchanged` episodes in a row; then one greedy test
// episode (no exploration, no updates) gives the trained T.
//
// With training.keep_best (not in the thesis), a greedy test of every agent's best snapshot
// (agent_core.h: its tables after the learning episode of the shortest T) flies first, then
// the greedy test of the final tables. The trained result is the shorter of the two (the
// final one on a tie), or the untrained episode if it is shorter than both: the policy kept
// is the best one the run found, the untrained policy included.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "uavcov/engine.h"
#include "uavcov/learners.h"
#include "uavcov/persist.h"

namespace uavcov {

// A checkpoint folder (docs/model.md, "Persistence"): every agent's table as of `episodes`
// learning episodes in DIR/agent-<id>.e<episodes>.qt, and DIR/training.json naming that
// episode count, written last: the commit marker. A checkpoint being written never touches
// the files the committed training.json names, so a save that fails half-way (a full disk,
// a kill) leaves the previous checkpoint whole. Older generations are removed after the
// commit.
std::string agent_table_file(const std::string& dir, int agent, std::uint64_t episodes);
// Removes agent `agent`'s table files in DIR other than those of the `keep` episode counts.
void remove_other_tables(const std::string& dir, int agent, const std::vector<std::uint64_t>& keep);
// One learner's table header, and restoring a loaded table (with MI-Q's tick count and
// generator). Team uses them; so does an agent process.
QTableHeader learner_header(const Learner& l, Algorithm algo, const Scenario& s, std::uint64_t episodes);
void restore_learner(Learner& l, QTable table, const QTableHeader& h);

// The N learners of one run, installed as the engine's policies (the engine owns them).
class Team {
 public:
  Team(Engine& engine, Algorithm algo, std::uint64_t run_seed);
  Algorithm algorithm() const { return algo_; }
  int size() const { return static_cast<int>(learners_.size()); }
  Learner& learner(int i) { return *learners_[static_cast<std::size_t>(i)]; }
  const Learner& learner(int i) const { return *learners_[static_cast<std::size_t>(i)]; }
  void set_training(bool on);
  std::size_t entries() const;
  std::size_t memory_bytes() const;

  // Every agent's table file of the checkpoint generation `episodes` in DIR, each atomically.
  void save(const std::string& dir, std::uint64_t episodes) const;
  // Loads every agent's table of the generation `episodes` from DIR (all or nothing).
  void load(const std::string& dir, std::uint64_t episodes);
  // Agent i comes back as a new process would: a fresh learner, an empty Q-table (its MI-Q
  // generator seeded as at the start).
  void restart(int i);

 private:
  QTableHeader header(int i, std::uint64_t episodes) const;
  std::unique_ptr<Learner> make(int i);
  void link_peers();
  Engine* engine_;
  Algorithm algo_;
  std::uint64_t run_seed_;
  std::vector<Learner*> learners_;
  std::unique_ptr<InProcessPeers> peers_;
};

struct TrainProgress {
  int episode = 0;  // 1-based count of episodes done
  double T = 0;
  double T_best = 0;
  double exploration = 0;  // MI-Q's P_e at the start of the episode; 0 for MC-Q
};

struct TrainOptions {
  int max_episodes = 0;    // N_T
  int stop_unchanged = 10;
  std::function<void(const TrainProgress&)> progress;  // after every episode
  int checkpoint_every = 0;
  std::function<void(int episodes, const std::vector<double>& history)> checkpoint;
  // The run's untrained episode: with training.keep_best, the floor of the trained result.
  const EpisodeResult* untrained = nullptr;
};

// N_T of the scenario for an algorithm: mcq.episodes or miq.episodes.
inline int training_episodes(const Scenario& s, Algorithm a) { return a == Algorithm::Mcq ? s.mcq.episodes : s.miq.episodes; }

// What injected faults did in one episode (only episodes where they did something).
struct EpisodeFaults {
  int episode = 0;
  long lost_exchanges = 0, delayed_exchanges = 0, lost_positions = 0, delayed_positions = 0;
  std::vector<LostAgent> lost_agents;
};

// Which policy a run's trained result is (training.keep_best; Final without it).
enum class Kept : std::uint8_t { Final, Best, Untrained };
const char* kept_name(Kept k);  // "final", "best", "untrained"

struct TrainResult {
  int episodes = 0;
  bool converged = false;        // stopped because T was unchanged
  std::vector<double> history;   // T of every training episode
  double T_best = 0;
  EpisodeResult final_episode;   // the greedy test episode of the final tables
  // training.keep_best: the probes (learning episodes done, greedy T), the greedy test of the
  // best snapshots, and what was kept.
  bool keep_best = false;
  struct Probe {
    int after = 0;  // learning episodes done
    double T = 0;
  };
  std::vector<Probe> probes;
  EpisodeResult best_episode;
  Kept kept = Kept::Final;
  EpisodeResult untrained_episode;  // when kept is Untrained: the run's untrained episode
  // The trained result: the kept policy's episode (the final greedy test without keep_best).
  const EpisodeResult& trained() const {
    return kept == Kept::Best ? best_episode : kept == Kept::Untrained ? untrained_episode : final_episode;
  }
  // The mode that flies the trained result again (Greedy, GreedyBest or Untrained).
  EpisodeMode trained_mode() const {
    return kept == Kept::Best ? EpisodeMode::GreedyBest : kept == Kept::Untrained ? EpisodeMode::Untrained : EpisodeMode::Greedy;
  }
  std::vector<EpisodeFaults> faults;  // per training episode where faults acted (this run's part)
};
// The faults of an episode, if any acted (false: nothing to record).
bool episode_faults(const EpisodeResult& r, EpisodeFaults& out);

// Runs one episode in a mode: in-process (LocalRunner) or over DDS (the coordinator).
class EpisodeRunner {
 public:
  virtual ~EpisodeRunner() = default;
  virtual EpisodeResult run(const std::vector<Vec2>& starts, EpisodeMode mode) = 0;
};

// Episodes are numbered from `next_episode` on (the untrained baseline of a training run is
// episode 0, so training starts at 1; docs/faults.md). A scripted restart gives the agent a
// fresh learner at the start of its episode.
class LocalRunner : public EpisodeRunner {
 public:
  LocalRunner(Engine& e, Team& t, int next_episode = 1) : engine_(&e), team_(&t), next_(next_episode) {}
  EpisodeResult run(const std::vector<Vec2>& starts, EpisodeMode mode) override;

 private:
  Engine* engine_;
  Team* team_;
  int next_;
};

// Trains from `starts` through `runner`, continuing `history` (resume) if given. The
// progress' exploration is MI-Q's P_e (5.11) at the ticks trained so far.
TrainResult train(EpisodeRunner& runner, const Scenario& s, Algorithm algo, const std::vector<Vec2>& starts,
                  const TrainOptions& opt, std::vector<double> history = {});
// The same, in-process.
TrainResult train(Engine& engine, Team& team, const std::vector<Vec2>& starts, const TrainOptions& opt,
                  std::vector<double> history = {});

// DIR/training.json: what a committed checkpoint holds.
struct CheckpointInfo {
  Algorithm algo = Algorithm::Miq;
  std::vector<double> history;  // T of every training episode; its size names the tables
  std::uint64_t episodes() const { return history.size(); }
};
// A checkpoint of the whole team: its tables, then training.json, then older generations go.
void save_checkpoint(const std::string& dir, const Team& team, const Scenario& s, const std::vector<double>& history);
// Commits a checkpoint whose tables are written (the agent processes of a fleet write their
// own): training.json (algorithm, scenario hash, agents, episodes, history), atomically.
void commit_checkpoint(const std::string& dir, Algorithm algo, const Scenario& s, const std::vector<double>& history);
// Reads and checks DIR/training.json: format, algorithm, scenario hash, agent count, and a
// history of T values an episode of this scenario can have (finite, whole ticks, within the
// time-out). Throws QTableFileError naming the file and the field.
CheckpointInfo read_checkpoint(const std::string& dir, Algorithm algo, const Scenario& s);
// Loads a checkpoint written by save_checkpoint (or a fleet); returns the history.
std::vector<double> load_checkpoint(const std::string& dir, Team& team, const Scenario& s);

}  // namespace uavcov
