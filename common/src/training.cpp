#include "uavcov/training.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "uavcov/faults.h"
#include "uavcov/fileio.h"
#include "uavcov/report.h"

namespace uavcov {

Team::Team(Engine& engine, Algorithm algo, std::uint64_t run_seed) : engine_(&engine), algo_(algo), run_seed_(run_seed) {
  for (int i = 0; i < engine.scenario().agents.count; ++i) {
    std::unique_ptr<Learner> l = make(i);
    learners_.push_back(l.get());
    engine.set_learner(i, std::move(l));
  }
  link_peers();
}

std::unique_ptr<Learner> Team::make(int i) {
  if (algo_ == Algorithm::Mcq) return std::make_unique<McqLearner>(engine_->scenario(), engine_->grid(), i);
  return std::make_unique<MiqLearner>(engine_->scenario(), engine_->grid(), i, run_seed_);
}

void Team::link_peers() {
  if (algo_ != Algorithm::Mcq) return;
  std::vector<McqLearner*> mcq;
  for (auto* l : learners_) mcq.push_back(static_cast<McqLearner*>(l));
  peers_ = std::make_unique<InProcessPeers>(mcq);
  for (auto* l : learners_) static_cast<McqLearner*>(l)->set_peers(peers_.get());
}

void Team::restart(int i) {
  const bool training = learners_[static_cast<std::size_t>(i)]->training();
  std::unique_ptr<Learner> l = make(i);
  l->set_training(training);
  learners_[static_cast<std::size_t>(i)] = l.get();
  engine_->set_learner(i, std::move(l));
  link_peers();
}

void Team::set_training(bool on) {
  for (auto* l : learners_) l->set_training(on);
}

std::size_t Team::entries() const {
  std::size_t n = 0;
  for (auto* l : learners_) n += l->table().size();
  return n;
}

std::size_t Team::memory_bytes() const {
  std::size_t n = 0;
  for (auto* l : learners_) n += l->table().memory_bytes();
  return n;
}

std::string agent_table_file(const std::string& dir, int agent, std::uint64_t episodes) {
  return dir + "/agent-" + std::to_string(agent) + ".e" + std::to_string(episodes) + ".qt";
}

void remove_other_tables(const std::string& dir, int agent, const std::vector<std::uint64_t>& keep) {
  namespace fs = std::filesystem;
  const std::string prefix = "agent-" + std::to_string(agent) + ".e";
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0 || name.size() <= prefix.size() + 3 || name.substr(name.size() - 3) != ".qt") continue;
    std::uint64_t e = 0;
    if (!parse_decimal(name.substr(prefix.size(), name.size() - prefix.size() - 3), e)) continue;
    if (std::find(keep.begin(), keep.end(), e) != keep.end()) continue;
    fs::remove(it->path(), ec);
  }
}

QTableHeader learner_header(const Learner& l, Algorithm algo, const Scenario& s, std::uint64_t episodes) {
  QTableHeader h;
  h.algorithm = algo;
  h.agent = static_cast<std::uint32_t>(l.agent());
  h.agents = static_cast<std::uint32_t>(s.agents.count);
  h.scenario_hash = scenario_hash(s);
  h.episodes = episodes;
  if (const auto* m = dynamic_cast<const MiqLearner*>(&l)) {
    h.training_ticks = m->training_ticks();
    h.rng = const_cast<MiqLearner*>(m)->rng().state();
  }
  return h;
}

void restore_learner(Learner& l, QTable table, const QTableHeader& h) {
  l.table() = std::move(table);
  if (auto* m = dynamic_cast<MiqLearner*>(&l)) {
    m->set_training_ticks(h.training_ticks);
    m->rng().set_state(h.rng);
  }
}

QTableHeader Team::header(int i, std::uint64_t episodes) const {
  return learner_header(*learners_[static_cast<std::size_t>(i)], algo_, engine_->scenario(), episodes);
}

void Team::save(const std::string& dir, std::uint64_t episodes) const {
  for (int i = 0; i < size(); ++i)
    save_qtable(agent_table_file(dir, i, episodes), learners_[static_cast<std::size_t>(i)]->table(), header(i, episodes));
}

void Team::load(const std::string& dir, std::uint64_t episodes) {
  std::vector<QTable> tables;
  std::vector<QTableHeader> headers(static_cast<std::size_t>(size()));
  for (int i = 0; i < size(); ++i) {
    const std::string file = agent_table_file(dir, i, episodes);
    tables.push_back(load_qtable(file, header(i, 0), learners_[static_cast<std::size_t>(i)]->keys().words(),
                                 &headers[static_cast<std::size_t>(i)]));
    if (headers[static_cast<std::size_t>(i)].episodes != episodes)
      throw QTableFileError(file + ": holds " + std::to_string(headers[static_cast<std::size_t>(i)].episodes) +
                            " episodes, its name and training.json say " + std::to_string(episodes));
  }
  // Every file is good: only now replace the tables.
  for (int i = 0; i < size(); ++i)
    restore_learner(*learners_[static_cast<std::size_t>(i)], std::move(tables[static_cast<std::size_t>(i)]),
                    headers[static_cast<std::size_t>(i)]);
}

EpisodeResult LocalRunner::run(const std::vector<Vec2>& starts, EpisodeMode mode) {
  const int episode = next_++;
  const Scenario& s = engine_->scenario();
  if (!s.faults.processes.empty()) {
    const ProcessSchedule schedule(s);
    for (int i = 0; i < team_->size(); ++i)
      if (schedule.restarts_at(i, episode)) team_->restart(i);
  }
  EpisodeOptions opt;
  opt.episode = episode;
  opt.mode = mode;
  return engine_->run(starts, opt);
}

TrainResult train(EpisodeRunner& runner, const Scenario& s, Algorithm algo, const std::vector<Vec2>& starts,
                  const TrainOptions& opt, std::vector<double> history) {
  TrainResult res;
  res.history = std::move(history);
  res.T_best = res.history.empty() ? 0.0 : *std::min_element(res.history.begin(), res.history.end());
  double ticks = 0;  // simulated ticks of the training so far, for MI-Q's P_e
  for (double T : res.history) ticks += std::llround((T - s.episode.init_time) / s.motion.dt) + 1;
  auto unchanged = [&] {
    const auto n = static_cast<std::size_t>(opt.stop_unchanged);
    if (opt.stop_unchanged <= 0 || res.history.size() < n) return false;
    return std::all_of(res.history.end() - static_cast<std::ptrdiff_t>(n), res.history.end(),
                       [&](double t) { return t == res.history.back(); });
  };
  while (static_cast<int>(res.history.size()) < opt.max_episodes && !(res.converged = unchanged())) {
    TrainProgress p;
    if (algo == Algorithm::Miq)
      p.exploration = miq_exploration(s.miq, ticks);
    const EpisodeResult r = runner.run(starts, EpisodeMode::Learning);
    EpisodeFaults f;
    if (episode_faults(r, f)) res.faults.push_back(std::move(f));
    ticks += r.ticks;
    const bool new_best = res.history.empty() || r.T < res.T_best;
    res.history.push_back(r.T);
    res.T_best = res.history.size() == 1 ? r.T : std::min(res.T_best, r.T);
    if (s.training.keep_best && new_best) {  // a probe: the tables as they are now, tested greedily
      const EpisodeResult g = runner.run(starts, EpisodeMode::Greedy);
      if (episode_faults(g, f)) res.faults.push_back(std::move(f));
      res.probes.push_back({static_cast<int>(res.history.size()), g.T});
    }
    p.episode = static_cast<int>(res.history.size());
    p.T = r.T;
    p.T_best = res.T_best;
    if (opt.progress) opt.progress(p);
    if (opt.checkpoint && opt.checkpoint_every > 0 && p.episode % opt.checkpoint_every == 0)
      opt.checkpoint(p.episode, res.history);
  }
  if (!res.converged) res.converged = unchanged();
  res.episodes = static_cast<int>(res.history.size());
  res.keep_best = s.training.keep_best;
  if (res.keep_best) {
    res.best_episode = runner.run(starts, EpisodeMode::GreedyBest);
    EpisodeFaults f;
    if (episode_faults(res.best_episode, f)) res.faults.push_back(std::move(f));
  }
  // Last, so that the tables the run ends with (checkpoints, checksums) are the final ones.
  res.final_episode = runner.run(starts, EpisodeMode::Greedy);
  if (res.keep_best) {
    if (res.best_episode.T < res.final_episode.T) res.kept = Kept::Best;
    if (opt.untrained != nullptr && opt.untrained->T < res.trained().T) {
      res.kept = Kept::Untrained;
      res.untrained_episode = *opt.untrained;
    }
  }
  return res;
}

const char* kept_name(Kept k) {
  return k == Kept::Best ? "best" : k == Kept::Untrained ? "untrained" : "final";
}

bool episode_faults(const EpisodeResult& r, EpisodeFaults& out) {
  if (r.lost_exchanges == 0 && r.delayed_exchanges == 0 && r.lost_positions == 0 && r.delayed_positions == 0 &&
      r.lost_agents.empty())
    return false;
  out.episode = r.episode;
  out.lost_exchanges = r.lost_exchanges;
  out.delayed_exchanges = r.delayed_exchanges;
  out.lost_positions = r.lost_positions;
  out.delayed_positions = r.delayed_positions;
  out.lost_agents = r.lost_agents;
  return true;
}

TrainResult train(Engine& engine, Team& team, const std::vector<Vec2>& starts, const TrainOptions& opt,
                  std::vector<double> history) {
  LocalRunner runner(engine, team, static_cast<int>(history.size()) + 1);
  return train(runner, engine.scenario(), team.algorithm(), starts, opt, std::move(history));
}

void commit_checkpoint(const std::string& dir, Algorithm algo, const Scenario& s, const std::vector<double>& history) {
  nlohmann::json j;
  j["format"] = "uavcov-checkpoint-2";
  j["algo"] = algorithm_name(algo);
  j["scenario_hash"] = hex64(scenario_hash(s));
  j["agents"] = s.agents.count;
  j["episodes"] = history.size();
  j["history"] = history;
  try {
    write_file_atomic(dir + "/training.json", j.dump() + "\n");
  } catch (const std::runtime_error& e) {
    throw QTableFileError(e.what());
  }
}

void save_checkpoint(const std::string& dir, const Team& team, const Scenario& s, const std::vector<double>& history) {
  team.save(dir, history.size());
  commit_checkpoint(dir, team.algorithm(), s, history);
  for (int i = 0; i < team.size(); ++i) remove_other_tables(dir, i, {history.size()});
}

CheckpointInfo read_checkpoint(const std::string& dir, Algorithm algo, const Scenario& s) {
  const std::string path = dir + "/training.json";
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(path, "checkpoint file", std::size_t{256} << 20));
  } catch (const FileReadError& e) {
    throw QTableFileError(std::string(e.what()) + " (no checkpoint here)");
  } catch (const nlohmann::json::exception& e) {
    throw QTableFileError(path + ": corrupt checkpoint: not JSON (" + e.what() + ")");
  }
  auto bad = [&](const std::string& field, const std::string& why) {
    throw QTableFileError(path + ": corrupt checkpoint: field '" + field + "' " + why);
  };
  if (!j.is_object()) bad("(top)", "is not an object");
  auto text = [&](const char* field) -> std::string {
    if (!j.contains(field) || !j[field].is_string()) bad(field, "missing or not a string");
    return j[field].get<std::string>();
  };
  if (text("format") != "uavcov-checkpoint-2") bad("format", "is not uavcov-checkpoint-2");
  CheckpointInfo c;
  const std::string a = text("algo");
  if (a != "mcq" && a != "miq") bad("algo", "is '" + a + "'");
  c.algo = parse_algorithm(a);
  if (c.algo != algo)
    throw QTableFileError(path + ": checkpoint is for algorithm " + a + ", expected " + algorithm_name(algo));
  if (text("scenario_hash") != hex64(scenario_hash(s)))
    throw QTableFileError(path + ": checkpoint is for another scenario (hash " + text("scenario_hash") + ", this one " +
                          hex64(scenario_hash(s)) + ")");
  if (!j.contains("agents") || !j["agents"].is_number_integer() || j["agents"].get<long long>() != s.agents.count)
    bad("agents", "is not agents.count = " + std::to_string(s.agents.count));
  if (!j.contains("history") || !j["history"].is_array()) bad("history", "missing or not a list");
  if (!j.contains("episodes") || !j["episodes"].is_number_unsigned() ||
      j["episodes"].get<std::uint64_t>() != j["history"].size())
    bad("episodes", "is not the length of the history (" + std::to_string(j["history"].size()) + ")");
  // Every T an episode of this scenario can have: whole ticks of motion.dt plus init_time,
  // within the time-out.
  const Grid g(s.area.width, s.area.height, s.sensing_radius);
  const double timeout = s.episode.timeout_factor * s.agents.count * t_min(g, s.agents.count, s.motion.v_max);
  const auto& h = j["history"];
  for (std::size_t k = 0; k < h.size(); ++k) {
    const std::string field = "history[" + std::to_string(k) + "]";
    if (!h[k].is_number()) bad(field, "is not a number");
    const double T = h[k].get<double>();
    const double ticks = (T - s.episode.init_time) / s.motion.dt;
    if (!std::isfinite(T) || ticks < 0 || T > timeout + s.episode.init_time + s.motion.dt ||
        std::fabs(ticks - std::round(ticks)) > 1e-6)
      bad(field, "= " + h[k].dump() + " is no episode time of this scenario (whole ticks of " +
                     std::to_string(s.motion.dt) + " s up to the time-out)");
    c.history.push_back(T);
  }
  return c;
}

std::vector<double> load_checkpoint(const std::string& dir, Team& team, const Scenario& s) {
  CheckpointInfo c = read_checkpoint(dir, team.algorithm(), s);
  team.load(dir, c.episodes());
  return std::move(c.history);
}

}  // namespace uavcov
