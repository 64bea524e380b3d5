#include "uavcov/training.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <fstream>
#include <nlohmann/json.hpp>

#include "uavcov/report.h"

namespace uavcov {

Team::Team(Engine& engine, Algorithm algo, std::uint64_t run_seed) : engine_(&engine), algo_(algo) {
  const Scenario& s = engine.scenario();
  std::vector<const McqLearner*> mcq;
  for (int i = 0; i < s.agents.count; ++i) {
    std::unique_ptr<Learner> l;
    if (algo == Algorithm::Mcq) {
      auto m = std::make_unique<McqLearner>(engine.scenario(), engine.grid(), i);
      mcq.push_back(m.get());
      l = std::move(m);
    } else {
      l = std::make_unique<MiqLearner>(engine.scenario(), engine.grid(), i, run_seed);
    }
    learners_.push_back(l.get());
    engine.set_policy(i, std::move(l));
  }
  if (algo == Algorithm::Mcq) {
    peers_ = std::make_unique<InProcessPeers>(mcq);
    for (auto* l : learners_) static_cast<McqLearner*>(l)->set_peers(peers_.get());
  }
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

std::string agent_table_file(const std::string& dir, int agent) {
  return dir + "/agent-" + std::to_string(agent) + ".qt";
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

static std::string agent_file(const std::string& dir, int i) { return agent_table_file(dir, i); }

void Team::save(const std::string& dir, std::uint64_t episodes) const {
  for (int i = 0; i < size(); ++i)
    save_qtable(agent_file(dir, i), learners_[static_cast<std::size_t>(i)]->table(), header(i, episodes));
}

std::uint64_t Team::load(const std::string& dir) {
  std::vector<QTable> tables;
  std::vector<QTableHeader> headers(static_cast<std::size_t>(size()));
  for (int i = 0; i < size(); ++i) {
    const QTableHeader want = header(i, 0);
    tables.push_back(load_qtable(agent_file(dir, i), want, learners_[static_cast<std::size_t>(i)]->keys().words(),
                                 &headers[static_cast<std::size_t>(i)]));
    if (headers[static_cast<std::size_t>(i)].episodes != headers[0].episodes)
      throw QTableFileError(agent_file(dir, i) + ": holds " + std::to_string(headers[static_cast<std::size_t>(i)].episodes) +
                            " episodes but agent-0.qt holds " + std::to_string(headers[0].episodes) +
                            " (tables from different checkpoints)");
  }
  // Every file is good: only now replace the tables.
  for (int i = 0; i < size(); ++i)
    restore_learner(*learners_[static_cast<std::size_t>(i)], std::move(tables[static_cast<std::size_t>(i)]),
                    headers[static_cast<std::size_t>(i)]);
  return headers.empty() ? 0 : headers[0].episodes;
}

EpisodeResult LocalRunner::run(const std::vector<Vec2>& starts, EpisodeMode mode) {
  if (mode == EpisodeMode::Untrained) throw std::logic_error("LocalRunner: the team's learners are installed");
  team_->set_training(mode == EpisodeMode::Learning);
  return engine_->run(starts);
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
      p.exploration = s.miq.p_stop + (s.miq.p_start - s.miq.p_stop) * std::exp(-s.miq.lambda_d * ticks);
    const EpisodeResult r = runner.run(starts, EpisodeMode::Learning);
    ticks += r.ticks;
    res.history.push_back(r.T);
    res.T_best = res.history.size() == 1 ? r.T : std::min(res.T_best, r.T);
    p.episode = static_cast<int>(res.history.size());
    p.T = r.T;
    p.T_best = res.T_best;
    if (opt.progress) opt.progress(p);
    if (opt.checkpoint && opt.checkpoint_every > 0 && p.episode % opt.checkpoint_every == 0)
      opt.checkpoint(p.episode, res.history);
  }
  if (!res.converged) res.converged = unchanged();
  res.episodes = static_cast<int>(res.history.size());
  res.final_episode = runner.run(starts, EpisodeMode::Greedy);
  return res;
}

TrainResult train(Engine& engine, Team& team, const std::vector<Vec2>& starts, const TrainOptions& opt,
                  std::vector<double> history) {
  LocalRunner runner(engine, team);
  return train(runner, engine.scenario(), team.algorithm(), starts, opt, std::move(history));
}

void save_training_json(const std::string& dir, Algorithm algo, const Scenario& s, const std::vector<double>& history) {
  nlohmann::json j;
  j["format"] = "uavcov-checkpoint-1";
  j["algo"] = algorithm_name(algo);
  j["scenario_hash"] = hex64(scenario_hash(s));
  j["agents"] = s.agents.count;
  j["episodes"] = history.size();
  j["history"] = history;
  write_file_atomic(dir + "/training.json", j.dump() + "\n");
}

void save_checkpoint(const std::string& dir, const Team& team, const Scenario& s, const std::vector<double>& history) {
  team.save(dir, history.size());
  save_training_json(dir, team.algorithm(), s, history);
}

std::vector<double> load_checkpoint(const std::string& dir, Team& team, const Scenario& s) {
  const std::string path = dir + "/training.json";
  std::ifstream in(path);
  if (!in) throw QTableFileError(path + ": no checkpoint here (cannot open training.json)");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    throw QTableFileError(path + ": corrupt checkpoint: " + e.what());
  }
  if (j.value("format", "") != "uavcov-checkpoint-1") throw QTableFileError(path + ": not a uavcov checkpoint");
  if (j.value("algo", "") != algorithm_name(team.algorithm()))
    throw QTableFileError(path + ": checkpoint is for algorithm " + j.value("algo", "?") + ", expected " +
                          algorithm_name(team.algorithm()));
  if (j.value("scenario_hash", "") != hex64(scenario_hash(s)))
    throw QTableFileError(path + ": checkpoint is for another scenario");
  std::vector<double> history = j.at("history").get<std::vector<double>>();
  const std::uint64_t episodes = team.load(dir);
  if (episodes != history.size())
    throw QTableFileError(path + ": names " + std::to_string(history.size()) + " episodes but the Q-tables hold " +
                          std::to_string(episodes));
  return history;
}

}  // namespace uavcov
