// The result writers: CSV and JSON carry what the episode computed, row for row.
#include <catch2/catch.hpp>

#include <sstream>

#include "helpers.h"
#include "uavcov/eval.h"
#include "uavcov/report.h"

using namespace uavcov;

namespace {
std::vector<std::vector<std::string>> csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream l(line);
    while (std::getline(l, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.push_back("");
    rows.push_back(cells);
  }
  return rows;
}
}  // namespace

TEST_CASE("trajectory.csv holds every tick of every agent, bit for bit", "[report]") {
  const Scenario s = test::paper(50);
  Engine e(s, Algorithm::Miq);
  EpisodeOptions opt;
  opt.trajectory = opt.coverage_curve = true;
  const EpisodeResult r = e.run(initial_positions(s, s.seed, 0), opt);
  const auto rows = csv(trajectory_csv(r, s.motion.dt));
  REQUIRE(rows.size() == 1 + static_cast<std::size_t>(r.ticks) * 3);
  CHECK(rows[0] == std::vector<std::string>{"tick", "time", "agent", "x", "y", "target_row", "target_col"});
  for (std::size_t k = 1; k < rows.size(); ++k) {
    const std::size_t t = (k - 1) / 3, i = (k - 1) % 3;
    REQUIRE(rows[k].size() == 7);
    REQUIRE(std::stoul(rows[k][0]) == t);
    REQUIRE(std::stod(rows[k][1]) == Approx(t * 0.5));
    REQUIRE(std::stoul(rows[k][2]) == i);
    // 17 significant digits: the printed position reads back as the same double.
    REQUIRE(std::stod(rows[k][3]) == r.positions[t * 3 + i].x());
    REQUIRE(std::stod(rows[k][4]) == r.positions[t * 3 + i].y());
    if (t + 1 < static_cast<std::size_t>(r.ticks)) {
      REQUIRE(std::stoi(rows[k][5]) == r.targets[t * 3 + i].row);
      REQUIRE(std::stoi(rows[k][6]) == r.targets[t * 3 + i].col);
    } else {
      REQUIRE(rows[k][5].empty());  // the last tick has no decision
    }
  }
  // The last tick's positions are where the agents' last visits were made from.
  const auto cov = csv(coverage_csv(r, s.motion.dt, 2500));
  REQUIRE(cov.size() == 1 + static_cast<std::size_t>(r.ticks));
  CHECK(cov[0] == std::vector<std::string>{"tick", "time", "covered_area_m2", "covered_fraction"});
  for (std::size_t t = 1; t < cov.size(); ++t) {
    REQUIRE(std::stod(cov[t][2]) == Approx(r.covered_area[t - 1]));
    REQUIRE(std::stod(cov[t][3]) == Approx(r.covered_area[t - 1] / 2500));
  }
}

TEST_CASE("episode, eval and train JSON name every field from the result", "[report]") {
  const Scenario s = test::paper(50);
  Engine e(s, Algorithm::Mcq);
  const EvalResult ev = evaluate(e, s.seed, 3);
  const EpisodeResult& r = ev.runs[1];
  const auto j = episode_json(r, e.grid());
  CHECK(j["T"] == r.T);
  CHECK(j["covered"] == r.covered);
  CHECK(j["grid"]["rows"] == 8);
  CHECK(j["T_min"] == r.T_min);
  CHECK(j["R"] == r.R);
  CHECK(j["ticks"] == r.ticks);
  CHECK(j["min_separation"] == r.min_separation);
  CHECK(j["trajectory_hash"] == hex64(r.hash));
  CHECK(j["decisions"] == r.decisions);
  CHECK(j["repeat_visits"] == r.repeat_visits);
  REQUIRE(j["agents"].size() == 3);
  std::size_t visits = 0;
  for (int i = 0; i < 3; ++i) {
    const auto& a = j["agents"][static_cast<std::size_t>(i)];
    CHECK(a["id"] == i);
    CHECK(a["start"][0] == r.agents[static_cast<std::size_t>(i)].start.x());
    REQUIRE(a["visited"].size() == r.agents[static_cast<std::size_t>(i)].visits.size());
    const Visit& v0 = r.agents[static_cast<std::size_t>(i)].visits.front();
    CHECK(a["visited"][0] == nlohmann::json({v0.cell.row, v0.cell.col, v0.tick, v0.earlier_coverings}));
    visits += a["visited"].size();
  }
  CHECK(visits == 64 + static_cast<std::size_t>(r.repeat_visits));
  const auto je = eval_json(ev);
  CHECK(je["inits"] == 3);
  CHECK(je["T_mean"] == ev.T_mean);
  CHECK(je["T_var"] == ev.T_var);
  REQUIRE(je["runs"].size() == 3);
  CHECK(je["runs"][1]["trajectory_hash"] == hex64(r.hash));
  CHECK(je["T"][2] == ev.runs[2].T);
  TrainResult tr;
  tr.episodes = 2;
  tr.history = {190.0, 180.5};
  tr.T_best = 180.5;
  tr.final_episode = r;
  const auto jt = train_json(tr, 200.0, e.grid());
  CHECK(jt["T_untrained"] == 200.0);
  CHECK(jt["T_final"] == r.T);
  CHECK(jt["history"] == nlohmann::json({190.0, 180.5}));
  CHECK(jt["final"] == j);
  const auto js = scenario_json(s, "");
  CHECK(js["file"] == "<defaults>");
  CHECK(js["hash"] == hex64(scenario_hash(s)));
  CHECK(js["agents"] == 3);
}
