#include "env.h"

#include <stdexcept>
#include <string>

namespace uavcov::py_env {
namespace {
// Thrown inside the worker when its episode is abandoned (a reset, the environment closed).
struct Abandoned {};
}  // namespace

// The fleet of one episode: the others' AgentCores as LocalFleet calls them, the Python
// agents' Brains in two halves, the round's asked decisions handed to the main thread.
class Env::Fleet : public uavcov::Fleet {
 public:
  explicit Fleet(Env& e) : e_(e) {}
  void start(const World& w) override {
    const auto& starts = w.positions();
    for (int i = 0; i < e_.s_.agents.count; ++i) {
      if (e_.is_python(i))
        e_.brains_[static_cast<std::size_t>(i)]->reset(e_.grid_.nearest(starts[static_cast<std::size_t>(i)]), w.episode(), starts,
                                                       w.alive_mask());
      else
        e_.engine_.agent(i).start(w.episode(), e_.o_.mode, starts, w.alive_mask());
    }
  }
  void decide(const std::vector<DecisionTask>& tasks, std::vector<Decision>& decisions,
              std::vector<const CellSet*>& maps) override {
    decisions.assign(tasks.size(), Decision{});
    maps.assign(tasks.size(), nullptr);
    std::vector<Asked> asked;
    // In task order, as LocalFleet: an agent's decision never depends on another's of the
    // same round, so finishing the Python agents' after the round's others changes nothing.
    for (std::size_t k = 0; k < tasks.size(); ++k) {
      const int i = tasks[k].agent;
      if (e_.is_python(i)) {
        Brain& b = *e_.brains_[static_cast<std::size_t>(i)];
        if (const DecisionContext* ctx = b.begin(tasks[k].request))
          asked.push_back({i, k, ctx, &tasks[k].request});
        else
          decisions[k] = b.finish(0);
        maps[k] = &b.map();
      } else {
        AgentCore& a = e_.engine_.agent(i);
        decisions[k] = a.decide(tasks[k].request);
        maps[k] = &a.map();
      }
    }
    if (asked.empty()) return;
    std::vector<int> actions;
    {
      std::unique_lock<std::mutex> lock(e_.mu_);
      e_.asked_ = asked;
      e_.waiting_ = true;
      e_.answered_ = false;
      e_.cv_.notify_all();
      e_.cv_.wait(lock, [&] { return e_.answered_ || e_.abandon_; });
      if (e_.abandon_) throw Abandoned{};
      actions = e_.actions_;
      e_.waiting_ = false;
      e_.asked_.clear();
    }
    for (std::size_t n = 0; n < asked.size(); ++n) {
      const Asked& a = asked[n];
      decisions[a.task] = e_.brains_[static_cast<std::size_t>(a.agent)]->finish(actions[n]);
      maps[a.task] = &e_.brains_[static_cast<std::size_t>(a.agent)]->map();
    }
  }
  void end_tick() override {}
  void finish(const EpisodeResult& r, const World& w) override {
    for (int i = 0; i < e_.s_.agents.count; ++i) {
      if (e_.is_python(i) || !w.alive(i)) continue;
      e_.engine_.agent(i).learn(r.R, r.T, r.ticks, w.neighbours(i));
    }
    for (int i = 0; i < e_.s_.agents.count; ++i)
      if (!e_.is_python(i)) e_.engine_.agent(i).settle();
  }

 private:
  Env& e_;
};

Env::Env(const Scenario& s, Options o)
    : s_(s),
      grid_(s.area.width, s.area.height, s.sensing_radius),
      o_(std::move(o)),
      python_(static_cast<std::size_t>(s.agents.count), 0),
      engine_(s_, o_.others),
      world_(s_, grid_) {
  for (int i : o_.python_agents) {
    if (i < 0 || i >= s.agents.count)
      throw std::invalid_argument("python_agents: agent " + std::to_string(i) + " does not exist (agents.count = " +
                                  std::to_string(s.agents.count) + ")");
    if (python_[static_cast<std::size_t>(i)]) throw std::invalid_argument("python_agents: agent " + std::to_string(i) + " twice");
    python_[static_cast<std::size_t>(i)] = 1;
  }
  if (o_.mode != EpisodeMode::Untrained) {
    if (!learns(o_.others))
      throw std::invalid_argument(std::string("mode ") + mode_name(o_.mode) + ": the others' algorithm " +
                                  algorithm_name(o_.others) + " does not learn");
    team_ = std::make_unique<Team>(engine_, o_.others, s_.seed);
  }
  brains_.resize(static_cast<std::size_t>(s.agents.count));
  for (int i = 0; i < s.agents.count; ++i) {
    if (!is_python(i)) continue;
    // The Python agent's own policy is never asked (case 1 is Python's); it records nothing.
    brains_[static_cast<std::size_t>(i)] =
        std::make_unique<Brain>(grid_, i, make_untrained_policy(Algorithm::Miq, s_.decision.tie_break, grid_, i, &s_.motion));
    for (Algorithm a : {Algorithm::Mcq, Algorithm::Miq}) {
      auto& v = builtins_[a];
      v.resize(static_cast<std::size_t>(s.agents.count));
      v[static_cast<std::size_t>(i)] = make_untrained_policy(a, s_.decision.tie_break, grid_, i, &s_.motion);
    }
  }
}

Env::~Env() { abandon(); }

void Env::abandon() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    abandon_ = true;
    cv_.notify_all();
  }
  if (worker_.joinable()) worker_.join();
  std::lock_guard<std::mutex> lock(mu_);
  abandon_ = false;
  waiting_ = answered_ = running_ = false;
  asked_.clear();
}

void Env::run_worker(std::vector<Vec2> starts, int episode) {
  std::optional<EpisodeResult> r;
  std::exception_ptr failed;
  try {
    Fleet fleet(*this);
    EpisodeOptions opt;
    opt.episode = episode;
    opt.mode = o_.mode;
    r = run_episode(s_, grid_, world_, fleet, starts, opt);
  } catch (const Abandoned&) {
  } catch (...) {
    failed = std::current_exception();
  }
  std::lock_guard<std::mutex> lock(mu_);
  result_ = std::move(r);
  failed_ = failed;
  running_ = false;
  asked_.clear();
  cv_.notify_all();
}

void Env::wait_for_worker(std::unique_lock<std::mutex>& lock) {
  cv_.wait(lock, [&] { return (waiting_ && !answered_) || !running_; });
  if (failed_) {
    std::exception_ptr f = failed_;
    failed_ = nullptr;
    std::rethrow_exception(f);
  }
}

void Env::reset(const std::vector<Vec2>& starts, int episode) {
  abandon();
  if (static_cast<int>(starts.size()) != s_.agents.count)
    throw std::invalid_argument(std::to_string(starts.size()) + " starts for " + std::to_string(s_.agents.count) + " agents");
  episode_ = episode;
  std::unique_lock<std::mutex> lock(mu_);
  result_.reset();
  failed_ = nullptr;
  running_ = true;
  worker_ = std::thread(&Env::run_worker, this, starts, episode);
  wait_for_worker(lock);
}

void Env::step(const std::vector<int>& actions) {
  std::unique_lock<std::mutex> lock(mu_);
  if (!running_ || !waiting_) throw std::logic_error("step: no decision is asked (reset first, or the episode is over)");
  if (actions.size() != asked_.size())
    throw std::invalid_argument("step: " + std::to_string(actions.size()) + " actions for " + std::to_string(asked_.size()) +
                                " decisions asked");
  for (std::size_t n = 0; n < asked_.size(); ++n) {
    const int a = actions[n];
    if (a < 1 || a > kActions || !asked_[n].ctx->restricted.has(a))
      throw std::invalid_argument("agent " + std::to_string(asked_[n].agent) + " at tick " + std::to_string(asked_[n].ctx->tick) +
                                  ": action " + std::to_string(a) + " is not one of its restricted actions A'_i (its action_mask)");
  }
  actions_ = actions;
  answered_ = true;
  cv_.notify_all();
  wait_for_worker(lock);
}

int Env::builtin(int agent, Algorithm algo) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = builtins_.find(algo);
  if (it == builtins_.end()) throw std::invalid_argument(std::string("builtin: no untrained ") + algorithm_name(algo) + " policy here (mcq, miq)");
  for (const Asked& a : asked_)
    if (a.agent == agent) return it->second[static_cast<std::size_t>(agent)]->select(*a.ctx);
  throw std::invalid_argument("builtin: agent " + std::to_string(agent) + " is asked no decision now");
}

}  // namespace uavcov::py_env
