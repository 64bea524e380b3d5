#include "uavcov/report.h"

#include <cstdio>
#include <sstream>

namespace uavcov {

std::string hex64(std::uint64_t v) {
  char buf[19];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

nlohmann::json episode_json(const EpisodeResult& r, const Grid& g) {
  nlohmann::json j;
  j["T"] = r.T;
  j["covered"] = r.covered;
  j["grid"] = {{"rows", g.rows()}, {"cols", g.cols()}};
  j["T_min"] = r.T_min;
  j["R"] = r.R;
  j["ticks"] = r.ticks;
  j["min_separation"] = r.min_separation;
  j["min_separation_tick"] = r.min_separation_tick;
  j["near_miss_ticks"] = r.near_miss_ticks;
  j["trajectory_hash"] = hex64(r.hash);
  j["decisions"] = r.decisions;
  j["rounds"] = r.rounds;
  j["conflicts"] = r.conflicts;
  j["unresolved_conflicts"] = r.unresolved_conflicts;
  j["repeat_visits"] = r.repeat_visits;
  j["diagonal_moves"] = r.diagonal_moves;
  nlohmann::json agents = nlohmann::json::array();
  for (std::size_t i = 0; i < r.agents.size(); ++i) {
    nlohmann::json visited = nlohmann::json::array();
    for (const Visit& v : r.agents[i].visits)
      visited.push_back({v.cell.row, v.cell.col, v.tick, v.earlier_coverings});
    agents.push_back({{"id", i},
                      {"start", {r.agents[i].start.x(), r.agents[i].start.y()}},
                      {"visited", visited}});
  }
  j["agents"] = agents;
  return j;
}

nlohmann::json scenario_json(const Scenario& s, const std::string& file) {
  return {{"file", file.empty() ? "<defaults>" : file}, {"hash", hex64(scenario_hash(s))}, {"seed", s.seed},
          {"comm_radius", s.comm_radius}, {"agents", s.agents.count}};
}

nlohmann::json eval_json(const EvalResult& e) {
  nlohmann::json j;
  j["inits"] = e.inits;
  j["T_mean"] = e.T_mean;
  j["T_var"] = e.T_var;
  j["covered_fraction"] = e.covered_fraction;
  j["min_separation"] = e.min_separation;
  nlohmann::json T = nlohmann::json::array(), runs = nlohmann::json::array();
  for (const auto& r : e.runs) {
    T.push_back(r.T);
    runs.push_back({{"T", r.T}, {"covered", r.covered}, {"trajectory_hash", hex64(r.hash)}, {"ticks", r.ticks},
                    {"rounds", r.rounds},
                    {"min_separation", r.min_separation},
                    {"min_separation_tick", r.min_separation_tick}});
  }
  j["T"] = T;
  j["runs"] = runs;
  return j;
}

nlohmann::json train_json(const TrainResult& r, double T_untrained, const Grid& g) {
  nlohmann::json j;
  j["episodes"] = r.episodes;
  j["converged"] = r.converged;
  j["T_untrained"] = T_untrained;
  j["T_final"] = r.final_episode.T;
  j["T_best"] = r.T_best;
  j["covered_final"] = r.final_episode.covered;
  j["history"] = r.history;
  j["final"] = episode_json(r.final_episode, g);
  return j;
}

std::string trajectory_csv(const EpisodeResult& r, double dt) {
  std::ostringstream o;
  o.precision(17);
  o << "tick,time,agent,x,y,target_row,target_col\n";
  const std::size_t n = r.agents.size();
  if (n == 0) return o.str();
  const std::size_t ticks = r.positions.size() / n;
  for (std::size_t t = 0; t < ticks; ++t) {
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2& p = r.positions[t * n + i];
      o << t << ',' << t * dt << ',' << i << ',' << p.x() << ',' << p.y() << ',';
      // The last tick (coverage complete or time-out) has no decision: no target row.
      if (t * n + i < r.targets.size())
        o << r.targets[t * n + i].row << ',' << r.targets[t * n + i].col;
      else
        o << ',';
      o << '\n';
    }
  }
  return o.str();
}

std::string coverage_csv(const EpisodeResult& r, double dt, double area) {
  std::ostringstream o;
  o.precision(10);
  o << "tick,time,covered_area_m2,covered_fraction\n";
  for (std::size_t t = 0; t < r.covered_area.size(); ++t)
    o << t << ',' << t * dt << ',' << r.covered_area[t] << ',' << r.covered_area[t] / area << '\n';
  return o.str();
}

}  // namespace uavcov
