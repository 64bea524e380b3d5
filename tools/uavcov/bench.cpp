// `uavcov bench`: untrained episodes per second on one core. The only place with a clock.
#include <chrono>
#include <cstdio>
#include <iostream>

#include "commands.h"
#include "uavcov/engine.h"
#include "uavcov/eval.h"
#include "uavcov/report.h"
#include "uavcov/training.h"

namespace uavcov::cli {
namespace {

struct Figure {
  std::string name;
  double episodes_per_s = 0;
  double ticks_per_episode = 0;
  double ns_per_agent_tick = 0;
  long episodes = 0;
};

Figure measure(const std::string& name, const Scenario& s, Algorithm algo, const EpisodeOptions& opt, double seconds,
               int inits = 64, int warm_up = 8) {
  Engine engine(s, algo);
  std::vector<std::vector<Vec2>> starts;
  for (int k = 0; k < inits; ++k) starts.push_back(initial_positions(s, s.seed, static_cast<std::uint64_t>(k)));
  using clock = std::chrono::steady_clock;
  // Warm up, then run whole rounds over the initial conditions until `seconds` pass.
  for (int k = 0; k < warm_up; ++k) engine.run(starts[static_cast<std::size_t>(k % inits)], opt);
  long episodes = 0, ticks = 0;
  std::uint64_t sink = 0;
  const auto t0 = clock::now();
  double elapsed = 0;
  do {
    for (const auto& st : starts) {
      const EpisodeResult r = engine.run(st, opt);
      ticks += r.ticks;
      sink ^= r.hash;
      ++episodes;
    }
    elapsed = std::chrono::duration<double>(clock::now() - t0).count();
  } while (elapsed < seconds);
  if (sink == 0x1234) std::fputc(' ', stderr);  // keep the results alive
  Figure f;
  f.name = name;
  f.episodes = episodes;
  f.episodes_per_s = episodes / elapsed;
  f.ticks_per_episode = static_cast<double>(ticks) / episodes;
  f.ns_per_agent_tick = elapsed * 1e9 / (static_cast<double>(ticks) * s.agents.count);
  return f;
}

// Training episodes per second: the learners update their tables every episode.
Figure measure_training(const std::string& name, const Scenario& s, Algorithm algo, int episodes) {
  Scenario sc = s;
  sc.training.stop_unchanged = 0;  // run every episode
  Engine engine(sc, algo);
  Team team(engine, algo, sc.seed);
  const auto starts = initial_positions(sc, sc.seed, 0);
  TrainOptions opt;
  opt.max_episodes = episodes;
  opt.stop_unchanged = 0;
  const auto t0 = std::chrono::steady_clock::now();
  const TrainResult r = train(engine, team, starts, opt);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Figure f;
  f.name = name + " (" + std::to_string(team.entries()) + " Q entries, " +
           std::to_string(team.memory_bytes() / std::max<std::size_t>(1, team.entries())) + " B/entry)";
  f.episodes = r.episodes;
  f.episodes_per_s = r.episodes / elapsed;
  f.ticks_per_episode = 0;
  for (double T : r.history) f.ticks_per_episode += T / sc.motion.dt + 1;
  f.ticks_per_episode /= static_cast<double>(r.history.size());
  f.ns_per_agent_tick = elapsed * 1e9 / (f.ticks_per_episode * r.episodes * sc.agents.count);
  return f;
}

}  // namespace

int run_bench(const Common& c, double seconds) {
  const Scenario paper = c.load();
  Scenario big = paper;
  apply_override(big, "agents.count=10");
  apply_override(big, "area.width=100");
  apply_override(big, "area.height=100");
  big.validate();

  EpisodeOptions summary, full;
  full.trajectory = full.coverage_curve = true;
  std::vector<Figure> figs;
  figs.push_back(measure("paper N=3 50x50 miq", paper, Algorithm::Miq, summary, seconds));
  figs.push_back(measure("paper N=3 50x50 mcq", paper, Algorithm::Mcq, summary, seconds));
  figs.push_back(measure("paper N=3 50x50 miq, full records", paper, Algorithm::Miq, full, seconds));
  figs.push_back(measure("N=10 100x100 miq", big, Algorithm::Miq, summary, seconds));
  figs.push_back(measure("N=10 100x100 mcq", big, Algorithm::Mcq, summary, seconds));
  Scenario fixed = paper;
  if (fixed.agents.initial_positions.empty())
    apply_override(fixed, "agents.initial_positions=[[21.875,9.375],[9.375,15.625],[40.625,40.625]]");
  const int train_episodes = std::max(200, static_cast<int>(seconds * 4000));
  figs.push_back(measure_training("training miq, paper fixed start", fixed, Algorithm::Miq, train_episodes));
  figs.push_back(measure_training("training mcq, paper fixed start", fixed, Algorithm::Mcq, train_episodes));

  // At scale: 100 UAVs on 300 m x 300 m, 1000 UAVs on 1 km x 1 km, a few
  // initial conditions each (an episode of 1000 takes seconds).
  auto scaled = [&](int n, double side) {
    Scenario x = paper;
    apply_override(x, "agents.count=" + std::to_string(n));
    apply_override(x, "area.width=" + std::to_string(side));
    apply_override(x, "area.height=" + std::to_string(side));
    x.validate();
    return x;
  };
  const Scenario s100 = scaled(100, 300), s1000 = scaled(1000, 1000);
  figs.push_back(measure("N=100 300x300 miq", s100, Algorithm::Miq, summary, 0, 4, 1));
  figs.push_back(measure("N=100 300x300 sweep", s100, Algorithm::Sweep, summary, 0, 4, 1));
  figs.push_back(measure("N=1000 1000x1000 miq (1 episode)", s1000, Algorithm::Miq, summary, 0, 1, 0));
  figs.push_back(measure("N=1000 1000x1000 sweep (1 episode)", s1000, Algorithm::Sweep, summary, 0, 1, 0));

  const double target = 20000.0;
  if (c.json) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& f : figs)
      j.push_back({{"name", f.name}, {"episodes_per_s", f.episodes_per_s}, {"ticks_per_episode", f.ticks_per_episode},
                   {"ns_per_agent_tick", f.ns_per_agent_tick}, {"episodes", f.episodes}});
    std::cout << nlohmann::json{{"bench", j}, {"target_paper_episodes_per_s", target},
                                {"target_miq_training_episodes_per_s", 10000.0}}
                     .dump()
              << std::endl;
    return 0;
  }
  std::printf("%-66s %11s %14s %14s\n", "episodes, one core", "episodes/s", "ticks/episode", "ns/agent-tick");
  for (const auto& f : figs)
    std::printf("%-66s %11.0f %14.1f %14.1f\n", f.name.c_str(), f.episodes_per_s, f.ticks_per_episode,
                f.ns_per_agent_tick);
  std::printf("paper scenario: %.2f x the 20000 episodes/s target (miq, summary records)\n",
              figs[0].episodes_per_s / target);
  std::printf("MI-Q training: %.2f x the 10000 episodes/s target\n", figs[5].episodes_per_s / 10000.0);
  return 0;
}

}  // namespace uavcov::cli
