// `uavcov train` and `uavcov eval --trained`.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <algorithm>
#include <iostream>
#include <limits>
#include <stdexcept>

#include <optional>

#include "commands.h"
#include "record_commands.h"
#include "progress.h"
#include "uavcov/eval.h"
#include "uavcov/report.h"
#include "uavcov/training.h"

namespace uavcov::cli {
namespace {

using Clock = std::chrono::steady_clock;

int episodes_for(const Scenario& s, Algorithm a, int override_episodes) {
  return override_episodes > 0 ? override_episodes : training_episodes(s, a);
}

}  // namespace

nlohmann::json train_report(const Common& c, const Scenario& s, Algorithm algo, std::uint64_t init, const EpisodeResult& untrained,
                            const TrainResult& r, const Team& team, double wall_s) {
  const Grid g(s.area.width, s.area.height, s.sensing_radius);
  nlohmann::json j = train_json(r, untrained.T, g);
  j["algo"] = algorithm_name(algo);
  j["q_entries"] = team.entries();
  std::string sums;
  for (int i = 0; i < team.size(); ++i) sums += (i ? "," : "") + hex64(table_checksum(team.learner(i).table()));
  j["q_checksums"] = sums;
  j["q_memory_bytes"] = team.memory_bytes();
  j["wall_s"] = wall_s;
  j["init"] = init;
  j["scenario"] = scenario_json(s, c.scenario);
  j["made"] = made(c, s, false);
  j["faults"] = faults_json(s);
  return j;
}

int run_train(const Common& c, const TrainArgs& a) {
  const Scenario s = c.load();
  const Algorithm algo = parse_learning_algorithm(a.algo, "train");
  Engine engine(s, algo);
  const std::vector<Vec2> starts = initial_positions(s, s.seed, a.init);
  EpisodeOptions records;
  records.trajectory = records.coverage_curve = records.network = !a.out.empty();
  std::unique_ptr<rec::InProcessRecorder> recorder;
  if (!a.record.empty()) {
    if (!a.load.empty() || !a.resume.empty())
      throw std::invalid_argument("--record: not with --load or --resume (a recording re-runs from empty Q-tables)");
    recorder = std::make_unique<rec::InProcessRecorder>(a.record, s, engine.grid(), engine,
                                                        run_info(c, s, "in-process", algorithm_name(algo), command_line()));
  }
  // Before the learners: all-zero tables. A recording has them installed already, as a fleet's
  // agents do, so that its statuses carry the same (empty) tables' checksums.
  std::optional<Team> early;
  if (recorder) {
    early.emplace(engine, algo, s.seed);
    records.mode = EpisodeMode::Untrained;
  }
  const EpisodeResult untrained = engine.run(starts, records);
  records.mode.reset();
  Team& team = early ? *early : early.emplace(engine, algo, s.seed);
  std::vector<double> history;
  if (!a.resume.empty()) {
    history = load_checkpoint(a.resume, team, s);
  } else if (!a.load.empty()) {
    team.load(a.load, read_checkpoint(a.load, algo, s).episodes());
  }
  const std::string save_dir = !a.resume.empty() ? a.resume : a.save;
  // Folders the finished training writes to are checked now, not after it.
  if (!save_dir.empty()) check_writable_folder(save_dir, "--save");
  if (!a.out.empty()) check_writable_folder(a.out, "--out");

  TrainOptions opt;
  opt.max_episodes = episodes_for(s, algo, a.episodes);
  opt.stop_unchanged = s.training.stop_unchanged;
  opt.untrained = &untrained;
  ProgressLine progress(algorithm_name(algo), progress_mode());
  opt.progress = [&](const TrainProgress& p) { progress.update(p, opt.max_episodes); };
  if (!save_dir.empty()) {
    opt.checkpoint_every = s.training.checkpoint_every;
    opt.checkpoint = [&](int, const std::vector<double>& h) { save_checkpoint(save_dir, team, s, h); };
  }
  const auto t0 = Clock::now();
  const TrainResult r = train(engine, team, starts, opt, history);
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  if (!save_dir.empty()) save_checkpoint(save_dir, team, s, r.history);
  nlohmann::json recording;
  if (recorder) {  // the greedy test's re-run below is not part of the run
    recording = finish_recording(*recorder);
    recorder.reset();
  }
  if (!a.out.empty()) {
    EpisodeOptions again = records;
    again.episode = r.trained().episode;
    again.mode = r.trained_mode();
    // The trained result again, with records (the untrained episode's records, if it was kept).
    const EpisodeResult trained = r.kept == Kept::Untrained ? untrained : engine.run(starts, again);
    if (trained.hash != r.trained().hash) throw std::logic_error("greedy test episode not reproducible");
    nlohmann::json ju = episode_json(untrained, engine.grid()), jt = episode_json(trained, engine.grid());
    write_episode_files(a.out + "/untrained", untrained, s, ju);
    write_episode_files(a.out + "/trained", trained, s, jt);
  }

  nlohmann::json j = train_report(c, s, algo, a.init, untrained, r, team, wall);
  if (!save_dir.empty()) j["saved"] = save_dir;
  if (!recording.is_null()) j["recording"] = recording;
  if (c.json) {
    std::cout << j.dump() << std::endl;
  } else {
    std::printf("%s trained %d episodes (%s) in %.1f s: untrained T = %.2f s, trained T = %.2f s, best %.2f s, "
                "%zu Q entries\n",
                algorithm_name(algo), r.episodes, r.converged ? "converged" : "episode limit", wall, untrained.T,
                r.trained().T, r.T_best, team.entries());
    if (r.keep_best)
      std::printf("keep_best: greedy test of the final tables %.2f s, of the best snapshot %.2f s; kept: %s\n",
                  r.final_episode.T, r.best_episode.T, kept_name(r.kept));
    if (!save_dir.empty()) std::printf("Q-tables and training.json in %s\n", save_dir.c_str());
  }
  return recording.is_null() || recording["ok"].get<bool>() ? 0 : 1;
}

nlohmann::json eval_trained_report(const Common& c, const Scenario& s, Algorithm algo, int inits, int episodes,
                                   const std::function<void(int done, double T, double T_best)>& progress) {
  std::vector<double> Tu, Tt;
  nlohmann::json runs = nlohmann::json::array();
  int covered = 0;
  double min_sep = std::numeric_limits<double>::infinity();
  for (int k = 0; k < inits; ++k) {
    Engine engine(s, algo);
    const auto starts = initial_positions(s, s.seed, static_cast<std::uint64_t>(k));
    const EpisodeResult u = engine.run(starts);
    Team team(engine, algo, derive_seed(s.seed, stream::kRun, static_cast<std::uint64_t>(k)));
    TrainOptions opt;
    opt.max_episodes = episodes_for(s, algo, episodes);
    opt.stop_unchanged = s.training.stop_unchanged;
    opt.untrained = &u;
    const TrainResult r = train(engine, team, starts, opt);
    Tu.push_back(u.T);
    Tt.push_back(r.trained().T);
    covered += r.trained().covered;
    min_sep = std::min(min_sep, r.trained().min_separation);
    runs.push_back({{"T_untrained", u.T}, {"T_trained", r.trained().T}, {"episodes", r.episodes},
                    {"converged", r.converged}, {"T_best", r.T_best}, {"covered", r.trained().covered},
                    {"min_separation", r.trained().min_separation}, {"near_miss_ticks", r.trained().near_miss_ticks}});
    if (r.keep_best)
      runs.back()["keep_best"] = {{"kept", kept_name(r.kept)},
                                  {"T_greedy_final", r.final_episode.T},
                                  {"T_greedy_best", r.best_episode.T},
                                  {"probes", r.probes.size()}};
    if (progress) progress(k + 1, r.trained().T, *std::min_element(Tt.begin(), Tt.end()));
  }
  double mu, vu, mt, vt;
  mean_and_variance(Tu, mu, vu);
  mean_and_variance(Tt, mt, vt);
  nlohmann::json j;
  j["algo"] = algorithm_name(algo);
  j["inits"] = inits;
  j["T_mean"] = mt;
  j["T_var"] = vt;
  j["covered_fraction"] = inits > 0 ? static_cast<double>(covered) / inits : 0.0;
  j["min_separation"] = min_sep;
  j["untrained"] = {{"T_mean", mu}, {"T_var", vu}, {"T", Tu}};
  j["T"] = Tt;
  j["runs"] = runs;
  j["scenario"] = scenario_json(s, c.scenario);
  j["made"] = made(c, s, false);
  j["faults"] = faults_json(s);
  return j;
}

int run_eval_trained(const Common& c, const std::string& algo_name, int inits, int episodes) {
  const Scenario s = c.load();
  const Algorithm algo = parse_learning_algorithm(algo_name, "eval --trained");
  ProgressLine progress(std::string(algorithm_name(algo)) + " eval, initial condition", progress_mode());
  const nlohmann::json j = eval_trained_report(c, s, algo, inits, episodes, [&](int done, double T, double T_best) {
    TrainProgress p;
    p.episode = done;
    p.T = T;
    p.T_best = T_best;
    progress.update(p, inits);
  });
  if (c.json) {
    std::cout << j.dump() << std::endl;
  } else {
    std::printf("%s, r_c = %g m, %d initial conditions: untrained T mean %.2f s (var %.2f), trained T mean %.2f s "
                "(var %.2f)\n",
                algorithm_name(algo), s.comm_radius, inits, j["untrained"]["T_mean"].get<double>(),
                j["untrained"]["T_var"].get<double>(), j["T_mean"].get<double>(), j["T_var"].get<double>());
  }
  return 0;
}

}  // namespace uavcov::cli
