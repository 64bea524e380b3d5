#include "uavcov/report.h"

#include "uavcov/fileio.h"

#include <cmath>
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
  j["area"] = {{"width", g.width()}, {"height", g.height()}};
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
  j["episode"] = r.episode;
  j["lost_agents"] = lost_agents_json(r.lost_agents);
  j["lost_exchanges"] = r.lost_exchanges;
  j["delayed_exchanges"] = r.delayed_exchanges;
  j["lost_positions"] = r.lost_positions;
  j["delayed_positions"] = r.delayed_positions;
  if (!r.network.empty()) {
    // The communication graph over the episode (network.csv per tick).
    GraphSummary g;
    long lost = 0, delayed = 0;
    for (const auto& n : r.network) {
      g.add(n.graph);
      lost += n.lost_links;
      delayed += n.delayed_links;
    }
    j["network"] = {{"mean_components", g.mean_components},
                    {"max_components", g.max_components},
                    {"mean_algebraic_connectivity", g.mean_connectivity},
                    {"min_algebraic_connectivity", g.min_connectivity},
                    {"mean_pairs_in_range", g.mean_pairs_in_range},
                    {"min_pairs_in_range", g.min_pairs_in_range},
                    {"link_ticks_lost", lost},
                    {"link_ticks_delayed", delayed}};
  }
  return j;
}

nlohmann::json lost_agents_json(const std::vector<LostAgent>& lost) {
  nlohmann::json a = nlohmann::json::array();
  for (const LostAgent& l : lost)
    a.push_back({{"agent", l.agent}, {"episode", l.episode}, {"tick", l.tick}, {"cause", loss_cause_name(l.cause)}});
  return a;
}

nlohmann::json faults_json(const Scenario& s) {
  const FaultsConfig& f = s.faults;
  if (f.empty()) return nullptr;
  auto window = [](const FaultWindow& w) {
    nlohmann::json j = {{"start", w.start}};
    if (std::isfinite(w.end)) j["end"] = w.end;
    if (w.episode >= 0) j["episode"] = w.episode;
    return j;
  };
  nlohmann::json links = nlohmann::json::array(), parts = nlohmann::json::array(), procs = nlohmann::json::array();
  for (const LinkFault& l : f.links) {
    nlohmann::json j = window(l.when);
    if (l.from >= 0) j["from"] = l.from;
    if (l.to >= 0) j["to"] = l.to;
    j["loss"] = l.loss;
    j["delay"] = l.delay;
    links.push_back(j);
  }
  for (const PartitionFault& p : f.partitions) {
    nlohmann::json j = window(p.when);
    j["groups"] = p.groups;
    parts.push_back(j);
  }
  for (const ProcessFault& p : f.processes) {
    nlohmann::json j;
    if (p.role == FaultRole::Agent) j["agent"] = p.agent;
    else j["role"] = p.role == FaultRole::World ? "world" : "coordinator";
    const char* k = p.kind == ProcessFaultKind::Kill ? "kill" : p.kind == ProcessFaultKind::Restart ? "restart" : "stall";
    j[k] = {{"episode", p.episode}, {"time", p.time}};
    if (p.kind == ProcessFaultKind::Stall) j[k]["seconds"] = p.seconds;
    procs.push_back(j);
  }
  return {{"links", links}, {"partitions", parts}, {"processes", procs},
          {"lost_cells", f.lost_cells == LostCells::Recover ? "recover" : "keep"}};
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
                    {"min_separation_tick", r.min_separation_tick},
                    {"near_miss_ticks", r.near_miss_ticks},
                    {"lost_agents", lost_agents_json(r.lost_agents)},
                    {"lost_exchanges", r.lost_exchanges},
                    {"delayed_exchanges", r.delayed_exchanges},
                    {"lost_positions", r.lost_positions},
                    {"delayed_positions", r.delayed_positions}});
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
  j["T_final"] = r.trained().T;
  j["T_best"] = r.T_best;
  j["covered_final"] = r.trained().covered;
  j["history"] = r.history;
  j["final"] = episode_json(r.trained(), g);
  if (r.keep_best) {
    nlohmann::json probes = nlohmann::json::array();
    for (const auto& p : r.probes) probes.push_back({{"after", p.after}, {"T", p.T}});
    j["keep_best"] = {{"kept", kept_name(r.kept)},
                      {"probes", probes},
                      {"T_greedy_final", r.final_episode.T},
                      {"T_greedy_best", r.best_episode.T},
                      {"trajectory_hash_final", hex64(r.final_episode.hash)},
                      {"trajectory_hash_best", hex64(r.best_episode.hash)}};
  }
  nlohmann::json faults = nlohmann::json::array();
  std::vector<LostAgent> lost;
  for (const EpisodeFaults& f : r.faults) {
    faults.push_back({{"episode", f.episode}, {"lost_exchanges", f.lost_exchanges}, {"delayed_exchanges", f.delayed_exchanges},
                      {"lost_positions", f.lost_positions}, {"delayed_positions", f.delayed_positions},
                      {"lost_agents", lost_agents_json(f.lost_agents)}});
    lost.insert(lost.end(), f.lost_agents.begin(), f.lost_agents.end());
  }
  if (r.keep_best) lost.insert(lost.end(), r.best_episode.lost_agents.begin(), r.best_episode.lost_agents.end());
  lost.insert(lost.end(), r.final_episode.lost_agents.begin(), r.final_episode.lost_agents.end());
  j["faults_per_episode"] = faults;
  j["lost_agents"] = lost_agents_json(lost);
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

void write_episode_files(const std::string& dir, const EpisodeResult& r, const Scenario& s, nlohmann::json& j) {
  const std::string traj = dir + "/trajectory.csv", cov = dir + "/coverage.csv", res = dir + "/episode.json",
                    net = dir + "/network.csv";
  j["files"] = {{"trajectory", traj}, {"coverage", cov}, {"result", res}};
  if (!r.network.empty()) j["files"]["network"] = net;
  write_file_atomic(traj, trajectory_csv(r, s.motion.dt));
  write_file_atomic(cov, coverage_csv(r, s.motion.dt, s.area.width * s.area.height));
  if (!r.network.empty()) write_file_atomic(net, network_csv(r, s.motion.dt));
  write_file_atomic(res, j.dump(2) + "\n");
}

std::string network_csv(const EpisodeResult& r, double dt) {
  std::ostringstream o;
  o.precision(10);
  o << "tick,time,agents,links,components,algebraic_connectivity,pairs_in_range,lost_links,delayed_links\n";
  for (std::size_t t = 0; t < r.network.size(); ++t) {
    const auto& n = r.network[t];
    o << t << ',' << t * dt << ',' << n.graph.agents << ',' << n.graph.links << ',' << n.graph.components << ','
      << n.graph.algebraic_connectivity << ',' << n.graph.pairs_in_range << ',' << n.lost_links << ',' << n.delayed_links
      << '\n';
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
