// Results as JSON and CSV: the core's results (episode, evaluation, training) and their field
// names. The commands and the coordinator add the fields of their own (made, processes, the
// wall profile, eval --trained's summary: tools/uavcov/train.cpp).
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "uavcov/engine.h"
#include "uavcov/fileio.h"
#include "uavcov/eval.h"
#include "uavcov/training.h"

namespace uavcov {

std::string hex64(std::uint64_t v);

// Fields: T, covered, grid.rows, grid.cols, T_min, ticks, min_separation, trajectory_hash,
// decisions, conflicts, unresolved_conflicts, repeat_visits, diagonal_moves, and agents[]
// with id, start [x, y] and visited [[row, col, tick, earlier_coverings], ...].
nlohmann::json episode_json(const EpisodeResult& r, const Grid& g);
// Fields: inits, T_mean, T_var, covered_fraction, min_separation, T (per run), and per run
// covered and trajectory_hash.
nlohmann::json eval_json(const EvalResult& e);

// What a run was asked to inject (faults.*) as JSON lists, or null for an unfaulted scenario.
nlohmann::json faults_json(const Scenario& s);
nlohmann::json lost_agents_json(const std::vector<LostAgent>& lost);
// The scenario a result was computed in: file ("<defaults>" if none), hash, seed, r_c, N.
nlohmann::json scenario_json(const Scenario& s, const std::string& file);

// Fields: episodes, converged, T_untrained, T_final (the greedy test; with keep_best, the
// kept result), T_best, covered_final, history (T per training episode), final (that
// episode), and with keep_best: keep_best {kept, T_greedy_final, T_greedy_best, hashes}.
nlohmann::json train_json(const TrainResult& r, double T_untrained, const Grid& g);

// tick,time,agent,x,y,target_row,target_col (needs EpisodeOptions::trajectory).
std::string trajectory_csv(const EpisodeResult& r, double dt);
// tick,time,covered_area_m2,covered_fraction (needs EpisodeOptions::coverage_curve).
std::string coverage_csv(const EpisodeResult& r, double dt, double area);
// One line per tick of EpisodeResult::network: the r_c graph's components, algebraic
// connectivity, fraction of pairs in range, links, and those the link filter lost or delayed.
std::string network_csv(const EpisodeResult& r, double dt);
// DIR/trajectory.csv, DIR/coverage.csv, DIR/network.csv (when recorded) and DIR/episode.json
// (j, with a "files" entry added). The episode must have been run with trajectory and
// coverage-curve records.
void write_episode_files(const std::string& dir, const EpisodeResult& r, const Scenario& s, nlohmann::json& j);

}  // namespace uavcov
