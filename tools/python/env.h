// The step-wise multi-agent environment of `import uavcov` (docs/python.md): an episode of
// the in-process engine whose Python-controlled agents are asked for their case-1 decisions
// (Brain::begin / finish), in the shape of PettingZoo's Parallel API. The engine's episode
// runs on a worker thread of the environment's own and waits, inside the Fleet interface,
// for the actions of the agents a round asks; the other agents are the built-in policies or
// learners, as `uavcov episode|train` fly them. Nothing of the core changes: the same world,
// tick loop and decisions, so an episode whose Python agents choose what the built-in
// policy chooses is the in-process episode, bit for bit (tests/python/test_env.py).
#pragma once
#include <condition_variable>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "uavcov/engine.h"
#include "uavcov/training.h"

namespace uavcov::py_env {

// One decision an agent of Python's is asked for: its context and request stay valid while
// the worker waits for the step that answers it.
struct Asked {
  int agent = 0;
  std::size_t task = 0;
  const DecisionContext* ctx = nullptr;
  const DecisionRequest* req = nullptr;
};

struct Options {
  std::vector<int> python_agents;   // the agents Python decides for (case 1)
  Algorithm others = Algorithm::Miq;  // the policy of the other agents
  EpisodeMode mode = EpisodeMode::Untrained;  // how the others fly (Learning: a Team that learns across episodes)
};

class Env {
 public:
  Env(const Scenario& s, Options o);
  ~Env();
  Env(const Env&) = delete;
  Env& operator=(const Env&) = delete;

  const Scenario& scenario() const { return s_; }
  const Grid& grid() const { return grid_; }
  const Options& options() const { return o_; }
  bool is_python(int agent) const { return python_[static_cast<std::size_t>(agent)] != 0; }

  // Starts episode `episode` from `starts` (an episode in flight is abandoned) and runs it up
  // to the first decision Python is asked for, or to its end.
  void reset(const std::vector<Vec2>& starts, int episode);
  // The decisions asked now (empty once the episode is over).
  const std::vector<Asked>& asked() const { return asked_; }
  // Answers every decision asked (actions[k] for asked()[k]; each checked against A'_i
  // first, std::invalid_argument naming the agent, tick and action) and runs on to the next.
  void step(const std::vector<int>& actions);
  bool over() const { return result_.has_value(); }
  const EpisodeResult& result() const { return *result_; }
  int episode() const { return episode_; }
  const Brain& brain(int agent) const { return *brains_[static_cast<std::size_t>(agent)]; }
  // What agent `agent`'s untrained built-in policy of `algo` (MC-Q or MI-Q) chooses for the
  // decision asked of it now.
  int builtin(int agent, Algorithm algo);
  Team* team() { return team_.get(); }
  // Abandons an episode in flight (its worker stops at its next decision).
  void close() { abandon(); }

 private:
  class Fleet;
  void run_worker(std::vector<Vec2> starts, int episode);
  void wait_for_worker(std::unique_lock<std::mutex>& lock);
  void abandon();

  Scenario s_;
  Grid grid_;
  Options o_;
  std::vector<char> python_;
  Engine engine_;  // the other agents' cores (and a Team's learners)
  std::unique_ptr<Team> team_;
  World world_;
  std::vector<std::unique_ptr<Brain>> brains_;  // the Python agents' brains (null for others)
  std::map<Algorithm, std::vector<std::unique_ptr<Policy>>> builtins_;

  std::thread worker_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool waiting_ = false;   // the worker waits for actions
  bool answered_ = false;  // the actions are there
  bool abandon_ = false;
  bool running_ = false;
  std::vector<int> actions_;
  std::vector<Asked> asked_;
  std::optional<EpisodeResult> result_;
  std::exception_ptr failed_;
  int episode_ = 0;
};

}  // namespace uavcov::py_env
