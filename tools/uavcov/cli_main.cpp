// The uavcov command line (cli.h).
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <csignal>
#include <cstdio>
#include <cstring>
#include <unistd.h>
#include <exception>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "record_commands.h"

#include "batch.h"
#include "cli.h"
#include "commands.h"
#include "progress.h"
#include "uavcov/dds/bus.h"
#include "uavcov/dds/process.h"
#include "uavcov/dds/security.h"
#include "uavcov/fileio.h"
#include "uavcov/persist.h"
#include "uavcov/scenario.h"

namespace {
using namespace uavcov;

// Errors keep one plain line on stderr ("uavcov: error: ..."), whatever the log level; a log
// file gets it too.
// A role's exit record (proc::write_exit_record) says the same, as data: `silent` names who
// went silent.
int fail(int status, const std::string& msg, const std::string& silent = "") {
  std::fprintf(stderr, "uavcov: error: %s\n", msg.c_str());
  proc::log_error_to_file(msg);
  proc::write_exit_record(status, status == proc::kExitBadInput ? "bad-input" : status == proc::kExitSilent ? "silent" : "failed",
                          msg, silent);
  return status;
}

// --algo: every algorithm's name is accepted here; commands that need a learner refuse the planners
// themselves, saying why (parse_learning_algorithm).
void add_algo(CLI::App* app, std::string& algo, const std::string& help) {
  app->add_option("--algo", algo, help)->check(CLI::IsMember({"mcq", "miq", "sweep", "route"}));
}
}  // namespace

namespace uavcov::cli {

int cli_main(int argc, char** argv, const RoleHooks& hooks) {
  const dds::Seams& seams = hooks.seams;
  CLI::App app{"uavcov: multi-UAV dynamic area coverage learned with reinforcement learning"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "all subcommands' help");

  Common common;
  std::string algo = "miq";
  std::uint64_t init = 0;
  std::string out_dir;
  int inits = 100;
  double seconds = 2.0;
  bool trained = false;
  TrainArgs train_args;

  auto* episode = app.add_subcommand("episode", "one untrained episode");
  add_common(episode, common);
  add_algo(episode, algo, "mcq | miq | sweep | route (the classical baselines: no learning)");
  episode->add_option("--init", init, "which initial condition of the seed (eval's run index)")->check(kDecimal);
  episode->add_option("--out", out_dir, "folder for trajectory.csv, coverage.csv and episode.json");
  std::string record_file;
  episode->add_option("--record", record_file, "record the episode's samples to FILE.mcap, as a fleet's recorder does");

  auto* eval = app.add_subcommand("eval", "K episodes from K initial conditions (untrained, or --trained): T mean and variance");
  add_common(eval, common);
  add_algo(eval, algo, "mcq | miq | sweep | route (the classical baselines: no learning)");
  eval->add_option("--inits", inits, "number of initial conditions K")->check(CLI::Range(1, 1000000));

  eval->add_flag("--trained", trained, "train per initial condition, then report the greedy runs");
  eval->add_option("--episodes", train_args.episodes, "training episodes per initial condition (default N_T)")
      ->check(CLI::Range(1, 1000000000));

  auto* train = app.add_subcommand("train", "train MC-Q or MI-Q from one initial condition, then a greedy test");
  add_common(train, common);
  add_algo(train, train_args.algo, "mcq | miq (sweep and route do not learn)");
  train->add_option("--init", train_args.init, "which initial condition of the seed (fixed positions if given)")
      ->check(kDecimal);
  train->add_option("--episodes", train_args.episodes, "maximum episodes (default: mcq.episodes / miq.episodes)")
      ->check(CLI::Range(1, 1000000000));
  train->add_option("--save", train_args.save, "checkpoint folder for the Q-tables and training.json");
  train->add_option("--load", train_args.load, "start from the Q-tables of the checkpoint in this folder");
  train->add_option("--out", train_args.out, "folder for the untrained and trained episodes' files");
  train->add_option("--resume", train_args.resume, "continue the checkpoint in this folder (and save there)");
  train->add_option("--record", train_args.record, "record every episode's samples to FILE.mcap, as a fleet's recorder does");

  LaunchArgs launch_args;
  int domain = 0, agent_id = -1;
  std::string positional_scenario;
  auto* launch = app.add_subcommand("launch", "world, coordinator and N agent processes over DDS on this host");
  add_common(launch, common);
  launch->add_option("scenario_file", positional_scenario, "scenario YAML file (or --scenario)");
  add_algo(launch, launch_args.algo, "mcq | miq | sweep | route (the classical baselines: no learning)");
  launch->add_option("--episodes", launch_args.episodes, "untrained episodes from K initial conditions")
      ->check(CLI::Range(1, 1000000));
  launch->add_flag("--train", launch_args.train, "untrained episode, training, greedy test (like `train`)");
  launch->add_option("--train-episodes", launch_args.train_episodes, "training episodes (default N_T)")
      ->check(CLI::Range(1, 1000000000));
  launch->add_option("--domain", launch_args.domain, "DDS domain id (default: a free one)")->check(CLI::Range(0, 232));
  launch->add_option("--out", launch_args.out, "folder for result.json, the episodes' trajectories and logs/");
  launch->add_option("--record", launch_args.record, "record every sample of the run to FILE.mcap (a recorder process of its own)");
  launch->add_option("--view", launch_args.view, "watch the run in the browser: a viewer process of its own on PORT (0: any free one)")
      ->check(CLI::Range(0, 65535));
  launch->add_option("--save", launch_args.save, "checkpoint folder: the agents' Q-tables and training.json");
  launch->add_option("--load", launch_args.load, "the agents start from the checkpoint in this folder");
  launch->add_option("--resume", launch_args.resume, "continue the fleet checkpoint in this folder (and save there)");
  launch->add_option("--checkpoint-every", launch_args.checkpoint_every,
                     "with --save/--resume: a checkpoint every K training episodes (training.checkpoint_every)")
      ->check(CLI::Range(1, 1000000000));
  launch->add_option("--wrap", launch_args.wrap,
                     "ROLE=COMMAND: run the processes of ROLE (world, coordinator, agent, agent-<i>) under COMMAND, "
                     "e.g. 'agent-0=valgrind --tool=callgrind'; repeatable");

  // A role that starts again with a new participant (a start-up that hung: Bus::check_start)
  // runs its own command line once more with the attempt's number (internal).
  int attempt = 0;
  std::string exit_record;
  bool insecure = false;
  auto add_attempt = [&](CLI::App* role) {
    role->add_option("--start-attempt", attempt, "the how-manieth start of this role's process (internal)")
        ->check(CLI::Range(0, 3))
        ->group("");
    role->add_option("--exit-record", exit_record, "write how this process ended, as JSON, to FILE (launch reads it)");
    role->add_flag("--insecure", insecure,
                   "without DDS Security (security.enabled=false): anyone on the domain can then join or forge samples, "
                   "and the result says it was made so");
  };
  auto* world = app.add_subcommand("world", "the world process (started by launch, or by hand on any host)");
  std::string world_out;
  world->add_option("--out", world_out, "write each untrained and greedy episode's trajectory, coverage and network files to DIR/episode-<k>/");
  add_common(world, common);
  world->add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232));
  add_attempt(world);
  auto* agent = app.add_subcommand("agent", "one UAV's process");
  add_common(agent, common);
  agent->add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232));
  agent->add_option("--id", agent_id, "agent id 0..N-1")->required();
  add_algo(agent, launch_args.algo, "mcq | miq | sweep | route (the classical baselines: no learning)");
  agent->add_option("--save", launch_args.save, "checkpoint folder: write DIR/agent-<id>.e<E>.qt when asked");
  agent->add_option("--load", launch_args.load, "start from this agent's table of the checkpoint in DIR");
  add_attempt(agent);
  auto* coordinator = app.add_subcommand("coordinator", "the episode lifecycle; prints the run's result");
  add_common(coordinator, common);
  coordinator->add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232));
  add_algo(coordinator, launch_args.algo, "mcq | miq | sweep | route (the classical baselines: no learning)");
  coordinator->add_option("--episodes", launch_args.episodes, "untrained episodes from K initial conditions")
      ->check(CLI::Range(1, 1000000));
  coordinator->add_flag("--train", launch_args.train, "untrained episode, training, greedy test");
  coordinator->add_option("--save", launch_args.save, "checkpoint folder: commit DIR/training.json (the agents write their tables)");
  coordinator->add_option("--resume", launch_args.resume, "continue the checkpoint in this folder (the agents --load it)");
  coordinator->add_option("--train-episodes", launch_args.train_episodes, "training episodes (default N_T)")
      ->check(CLI::Range(1, 1000000000));
  coordinator->add_flag("--progress-json", launch_args.progress_json, "progress as JSON lines on stdout (internal)")
      ->group("");
  add_attempt(coordinator);

  RecordArgs record_args;
  auto* record = app.add_subcommand("record", "record a running fleet's samples to an MCAP file (docs/recording.md)");
  add_common(record, common);
  record->add_option("--domain", record_args.domain, "the fleet's DDS domain id")->check(CLI::Range(0, 232));
  record->add_option("--out", record_args.out, "the recording, FILE.mcap");
  record->add_option("--algo", record_args.algo, "the fleet's algorithm, for the metadata (else read from its joins)")
      ->check(CLI::IsMember({"mcq", "miq", "sweep", "route"}));
  record->add_flag("--keep", record_args.keep, "go on recording after the run is over, until stopped");
  std::string made_by;
  record->add_option("--made-by", made_by, "the command line the metadata names (launch's own)")->group("");
  bool record_insecure = false;
  record->add_flag("--insecure", record_insecure, "join a fleet that runs without DDS Security");
  auto* record_info = record->add_subcommand("info", "what a recording holds: topics, counts, duration, episodes, faults");
  std::string info_file;
  bool info_json = false;
  record_info->add_option("FILE", info_file, "a recording (.mcap)")->required();
  record_info->add_flag("--json", info_json, "as JSON");

  ViewArgs view_args;
  auto* view = app.add_subcommand("view", "watch a live fleet or a recording in the browser (docs/guide.md)");
  add_common(view, common);
  view->add_option("FILE", view_args.file, "a recording (.mcap) to play; without it, a live fleet on --domain");
  view->add_option("--domain", view_args.domain, "a live fleet's DDS domain id")->check(CLI::Range(0, 232));
  view->add_option("--port", view_args.port, "the page's port on 127.0.0.1 (0: any free one)")->check(CLI::Range(0, 65535));
  bool view_insecure = false;
  view->add_flag("--insecure", view_insecure, "watch a fleet that runs without DDS Security");

  ReplayArgs replay_args;
  auto* replay = app.add_subcommand("replay", "check a recording against the in-process engine, or publish it on a domain");
  add_common(replay, common);
  replay->add_option("FILE", replay_args.file, "a recording (.mcap)")->required();
  replay->add_flag("--check", replay_args.check, "re-run its scenario and seed in-process and compare message by message");
  replay->add_flag("--publish", replay_args.publish, "play its samples onto --domain in recorded order");
  replay->add_option("--domain", replay_args.domain, "with --publish: the DDS domain id")->check(CLI::Range(0, 232));
  replay->add_option("--rate", replay_args.rate, "with --publish: times recorded speed")->check(CLI::Range(1e-3, 1e6));
  replay->add_option("--out", replay_args.out,
                     "with --check: each untrained and greedy episode's files in DIR/episodes (uavcov plot DIR), once "
                     "the replay is identical to the recording");
  bool replay_insecure = false;
  replay->add_flag("--insecure", replay_insecure, "with --publish: publish without DDS Security");

  auto* compare = app.add_subcommand(
      "compare", "paired statistics of two methods over the initial conditions their batch folders share: the mean "
                 "difference with a 95 % bootstrap interval, the Wilcoxon signed-rank p-value, wins/ties/losses "
                 "(docs/batches.md)");
  CompareArgs compare_args;
  compare->add_option("SIDES", compare_args.sides,
                      "DIR_A DIR_B, each a batch's --out folder, optionally DIR:KEY=VALUE,... to pick its rows (keys: algo, "
                      "kind = untrained | trained | planned, part, or any scenario key); or one DIR with --against")
      ->required();
  compare->add_option("--by", compare_args.by, "group by these keys (e.g. comm.radius): one comparison per value");
  compare->add_option("--against", compare_args.against,
                      "with one DIR: KEY=VALUE,... picking the method every other method of DIR is compared with");
  compare->add_option("--resamples", compare_args.resamples, "bootstrap resamples (default 10000)")->check(CLI::Range(100, 10000000));
  compare->add_flag("--json", compare_args.json, "as JSON");
  compare->add_flag("--markdown", compare_args.markdown, "as a Markdown table");

  auto* keys = app.add_subcommand("keys", "list every scenario key with its default and bounds");
  bool keys_json = false, keys_markdown = false;
  keys->add_flag("--json", keys_json, "as JSON");
  keys->add_flag("--markdown", keys_markdown, "as the Markdown reference of docs/keys.md");

  auto* topics = app.add_subcommand("topics", "list the fleet's topics: name, type, QoS, who writes and who reads");
  bool topics_json = false, topics_markdown = false;
  topics->add_flag("--json", topics_json, "as JSON");
  topics->add_flag("--markdown", topics_markdown, "as the Markdown reference of docs/topics.md");

  auto* batch = app.add_subcommand("batch", "run a scenario batch on a pool of workers; resumable (docs/batches.md)");
  BatchArgs batch_args;
  std::string shard;
  batch->add_option("FILE", batch_args.file, "batch file (scenarios/batches/*.yaml)");
  batch->add_option("--out", batch_args.out, "results folder: runs.jsonl, runs.csv, summary.csv, summary.md");
  batch->add_option("--jobs", batch_args.jobs, "worker processes (default: one per core)")->check(CLI::Range(1, 256));
  batch->add_option("--shard", shard, "I/N: run the I-th of N disjoint slices of the batch");
  auto* batch_merge = batch->add_subcommand("merge", "combine shard folders, checking every run is there exactly once");
  batch_merge->add_option("DIRS", batch_args.merge_dirs, "the shards' --out folders")->required();
  batch_merge->add_option("--out", batch_args.out, "the merged results folder")->required();

  auto* plot = app.add_subcommand("plot", "every figure uavcov draws: of a batch's results (T and s² against each swept key, "
                                          "convergence curves; the paper batch: the thesis' chapter 6), of the fault "
                                          "experiments, or of episodes (episode, train or launch --out: paths, coverage, "
                                          "the communication graph)");
  std::string plot_dir, plot_out;
  plot->add_option("DIR", plot_dir, "a batch's --out folder, tools/fault_experiments.sh's, an episode, train or launch --out folder, or a "
                   "recording (FILE.mcap: its untrained and greedy episodes, replayed and checked, in FILE-plot/)")->required();
  plot->add_option("--out", plot_out, "folder for the figures (default DIR/figures)");
  bool plot_animate = false;
  plot->add_flag("--animate", plot_animate,
                 "episode folders: also an animation of each episode, EPISODE_DIR/episode.gif (at most 90 frames)");

  auto* security = app.add_subcommand("security", "DDS Security files for a fleet (docs/security.md)");
  security->require_subcommand(1);
  auto* sec_init = security->add_subcommand("init", "make a CA, an identity per process and their permissions in DIR");
  std::string sec_dir, sec_identity;
  uavcov::dds::security::InitOptions sec_opts;
  sec_init->add_option("DIR", sec_dir, "folder to write (its CA is reused if present)")->required();
  sec_init->add_option("--agents", sec_opts.agents, "UAVs of the fleet (agent-0 .. agent-(N-1))")->required()->check(CLI::Range(1, 1000));
  sec_init->add_option("--days", sec_opts.days, "validity of identities and permissions")->check(CLI::Range(1, 36500));
  sec_init->add_option("--domain", sec_opts.domain, "the one DDS domain allowed (default: any)")->check(CLI::Range(0, 232));
  std::string sec_protection = "none";
  sec_init->add_option("--protection", sec_protection,
                       "beyond authentication and access control: none, sign (every RTPS message), encrypt (AES-GCM on "
                       "everything)")
      ->check(CLI::IsMember({"none", "sign", "encrypt"}))
      ->capture_default_str();
  auto* sec_check = security->add_subcommand("check", "check the files of one identity as a process would before starting");
  int sec_domain = 0;
  sec_check->add_option("DIR", sec_dir, "the security folder")->required();
  sec_check->add_option("--identity", sec_identity, "world, coordinator or agent-<i>")->required();
  sec_check->add_option("--domain", sec_domain, "DDS domain id")->check(CLI::Range(0, 232));

  auto* bench = app.add_subcommand("bench", "episodes per second on one core; --dds: the distributed runtime's cost");
  add_common(bench, common);
  bench->add_option("--seconds", seconds, "time per measurement")->check(CLI::Range(0.05, 600.0));
  bool bench_dds = false;
  int bench_episodes = 8;
  bench->add_flag("--dds", bench_dds, "the distributed runtime: round trip, fleets of 3, 10, 30, 100 agents");
  bench->add_option("--episodes", bench_episodes, "with --dds: 2 x this many episodes per fleet of up to 30 agents, a quarter (at least 2) for larger ones, as many for each fleet of the security figures (plain and default at N = 3 and 10, twice each; signed and encrypted at N = 3), 38 x this many for each recording run at N = 3 and 15 x at N = 10 (about 4 s of run each by default)")->check(CLI::Range(1, 10000));
  std::vector<int> bench_agents = {3, 10, 30, 100};
  bench->add_option("--agents", bench_agents, "the fleet sizes of --dds (3 comes first in any case)")
      ->delimiter(',')
      ->check(CLI::Range(1, 118));
  int bench_turns = 3;
  bench->add_option("--turns", bench_turns,
                    "with --dds: runs of each fleet of up to 30 agents, its bare fleet and a round trip, in turn")
      ->check(CLI::Range(1, 20));
  auto* pong = app.add_subcommand("dds-pong", "the answering side of bench --dds (internal)");
  pong->group("");
  add_common(pong, common);
  pong->add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232));
  int pong_id = -1;
  pong->add_option("--id", pong_id, "a pong of the bare fleet")->check(CLI::Range(0, 117));
  BareFleetArgs bare;
  pong->add_option("--bare-fleet", bare.agents, "ask a bare fleet of this many pongs")->check(CLI::Range(1, 118));
  pong->add_option("--requests", bare.requests, "the bare fleet's requests per round")->check(CLI::Range(1.0, 117.0));
  pong->add_option("--rounds", bare.rounds, "the bare fleet's rounds")->check(CLI::Range(1, 1000000));
  pong->add_option("--neighbours", bare.neighbours, "the bare fleet's neighbours per request (the fleet's average)")
      ->check(CLI::Range(0.0, 999.0));
  pong->add_option("--words", bare.words, "64-bit words of a γ-map in the bare fleet's messages")->check(CLI::Range(1, 1024));

  if (argc > 1 && argv[1][0] != '-') {
    const std::string sub = argv[1];
    std::string names;
    bool known = false;
    for (const CLI::App* s : app.get_subcommands({})) {
      known = known || s->get_name() == sub;
      if (s->get_group().empty()) continue;  // internal: not listed
      names += (names.empty() ? "" : ", ") + s->get_name();
    }
    if (!known)
      return fail(proc::kExitBadInput, "unknown subcommand '" + sub + "' (allowed: " + names + "; see uavcov --help)");
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    for (char& ch : what)
      if (ch == '\n') ch = ' ';
    return fail(proc::kExitBadInput, what + " (see uavcov --help)");
  }

  // The process roles and the launcher stop cleanly on SIGINT, SIGTERM and SIGHUP; the
  // in-process commands keep the default action (they hold nothing to clean up).
  const bool process = *launch || *world || *agent || *coordinator || *pong || (*bench && bench_dds) ||
                       (*record && !*record_info) || (*replay && replay_args.publish) || *view;
  for (int k = 0; k < argc; ++k) command_line() += (k ? " " : "") + std::string(argv[k]);
  std::unique_ptr<proc::SignalStop> signals;
  try {
    std::string name = "uavcov";
    if (*world) name = "world";
    if (*agent) name = "agent " + std::to_string(agent_id);
    if (*coordinator) name = "coordinator";
    if (*launch) name = "launch";
    proc::LogOptions log = common.log;
    // In-process commands say nothing below a warning unless asked; processes say what they
    // do, and so does long work whose progress goes to a log (not a terminal: progress.h).
    const bool long_work = (*train || *eval) && !stderr_is_terminal();
    if (log.level.empty()) log.level = process || long_work ? "info" : "warn";
    proc::init_logging(name, log);
    if (process) {
      signals = std::make_unique<proc::SignalStop>();
    } else {
      // An in-process command keeps the default action of a stop signal, less the temporary
      // file of a save under way (a checkpoint, an --out file): the old file or the new one
      // stays, never a .tmp.<pid> beside them.
      for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
        struct sigaction sa {};
        sa.sa_handler = [](int sig) {
          remove_temporary_file();
          ::signal(sig, SIG_DFL);
          ::raise(sig);
        };
        sigemptyset(&sa.sa_mask);
        ::sigaction(sig, &sa, nullptr);
      }
    }

    if (*episode) return run_episode(common, algo, init, out_dir, record_file);
    if (*eval) return trained ? run_eval_trained(common, algo, inits, train_args.episodes) : run_eval(common, algo, inits);
    if (*train) return run_train(common, train_args);
    if (*launch) {
      if (!positional_scenario.empty()) {
        if (!common.scenario.empty()) throw ScenarioError("launch: give the scenario once (positional or --scenario)");
        common.scenario = positional_scenario;
      }
      return run_launch(common, launch_args);
    }
    if (*world || *agent || *coordinator) {
      proc::set_exit_record(exit_record, *world ? "world" : *agent ? "agent" : "coordinator", *agent ? agent_id : -1);
      if (insecure) common.sets.push_back("security.enabled=false");
      const int status = *world   ? run_world_role(common, domain, seams, world_out)
                         : *agent ? run_agent_role(common, domain, agent_id, launch_args, seams, hooks.untrained_policy)
                                  : run_coordinator_role(common, domain, launch_args, seams);
      proc::write_exit_record(status, "ok", "run over");
      return status;
    }
    if (*record_info) return run_record_info(info_file, info_json);
    if (*record) {
      if (record_insecure) common.sets.push_back("security.enabled=false");
      record_args.command = made_by.empty() ? command_line() : made_by;
      return run_record(common, record_args);
    }
    if (*view) {
      if (view_insecure) common.sets.push_back("security.enabled=false");
      return run_view(common, view_args);
    }
    if (*replay) {
      if (replay_insecure) common.sets.push_back("security.enabled=false");
      return run_replay(common, replay_args);
    }
    if (*keys) return run_keys(keys_json, keys_markdown);
    if (*compare) return run_compare(common, compare_args);
    if (*topics) return run_topics(topics_json, topics_markdown);
    if (*batch_merge) return run_batch_merge(batch_args);
    if (*plot) {
      // A batch's results, or the episode files of episode/train/launch --out.
      namespace fs = std::filesystem;
      // A recording: its episodes flown again in-process and checked identical (replay --check
      // --out), then drawn as any episode folder.
      if (fs::is_regular_file(plot_dir) && fs::path(plot_dir).extension() == ".mcap") {
        ReplayArgs r;
        r.file = plot_dir;
        r.check = true;
        r.out = plot_out.empty() ? (fs::path(plot_dir).parent_path() / fs::path(plot_dir).stem()).string() + "-plot"
                                 : plot_out;
        if (const int st = run_replay(common, r); st != proc::kExitOk) return st;
        std::fflush(stdout);  // its lines, before python3 takes this process's place
        plot_dir = r.out;
        plot_out.clear();
      }
      const bool episodes = !fs::exists(fs::path(plot_dir) / "runs.jsonl") &&
                            (fs::exists(fs::path(plot_dir) / "trajectory.csv") || fs::exists(fs::path(plot_dir) / "episodes") ||
                             fs::exists(fs::path(plot_dir) / "untrained"));
      // The fault experiments' folder (tools/fault_experiments.sh): its own figures and table.
      const bool faults = !episodes && fs::exists(fs::path(plot_dir) / "loss-0-mcq-untrained.json");
      const std::string script = std::string(UAVCOV_SOURCE_DIR) + (episodes ? "/tools/plot_episode.py"
                                                                   : faults ? "/tools/plot_faults.py"
                                                                            : "/tools/plot_batch.py");
      if (plot_animate && !episodes)
        throw std::invalid_argument("plot --animate: " + plot_dir +
                                    " is a batch's results; animations are of episodes (episode, train or launch --out)");
      std::vector<std::string> args = {"/usr/bin/python3", script, plot_dir};
      if (!plot_out.empty()) args.push_back(plot_out);
      if (plot_animate) args.push_back("--animate");
      std::vector<char*> argv2;
      for (auto& x : args) argv2.push_back(x.data());
      argv2.push_back(nullptr);
      ::execv(argv2[0], argv2.data());
      throw std::runtime_error("plot: cannot run /usr/bin/python3 " + script + ": " + std::strerror(errno) +
                               " (apt-get install python3-matplotlib)");
    }
    if (*batch) {
      if (batch_args.file.empty() || batch_args.out.empty()) throw std::invalid_argument("batch: give FILE and --out DIR");
      if (!shard.empty()) {
        const auto slash = shard.find('/');
        std::uint64_t i = 0, n = 0;
        if (slash == std::string::npos || !parse_decimal(shard.substr(0, slash), i) || !parse_decimal(shard.substr(slash + 1), n) ||
            i < 1 || i > n || n > 100000)
          throw std::invalid_argument("--shard " + shard + ": I/N with 1 <= I <= N");
        batch_args.shard_i = static_cast<int>(i);
        batch_args.shard_n = static_cast<int>(n);
      }
      return run_batch(batch_args);
    }
    if (*sec_init) {
      sec_opts.protection = uavcov::dds::security::parse_protection(sec_protection);
      const auto files = uavcov::dds::security::init(sec_dir, sec_opts);
      std::cout << "wrote " << files.size() << " files to " << sec_dir << " for a fleet of " << sec_opts.agents
                << " agents; keep ca.key off the fleet's hosts (docs/security.md)" << std::endl;
      return 0;
    }
    if (*sec_check) {
      const auto f = uavcov::dds::security::check(sec_dir, sec_identity, sec_domain);
      std::cout << sec_identity << ": " << f.certificate << " and " << f.permissions << " are valid for domain " << sec_domain
                << std::endl;
      return 0;
    }
    if (*bench) return bench_dds ? run_bench_dds(common, bench_episodes, bench_agents, bench_turns) : run_bench(common, seconds);
    if (*pong) return bare.agents > 0 ? run_bare_fleet(common, domain, bare) : run_pong(common, domain, pong_id, bare.words);
  } catch (const proc::Stopped&) {
    const int sig = proc::stop_signal() > 0 ? proc::stop_signal() : SIGTERM;
    spdlog::info("stopped by signal {} ({})", sig, strsignal(sig));
    proc::write_exit_record(128 + sig, "stopped", std::string("stopped by ") + strsignal(sig), "", sig);
    return 128 + sig;
  } catch (const uavcov::dds::ContractError& e) {
    return fail(proc::kExitBadInput, e.what());
  } catch (const uavcov::dds::HandshakeStuck& e) {
    // Before any run: this process starts again, as itself, with a new participant (its old
    // one is gone, so the coordinator forgets it). A few times at most.
    if (attempt >= 3) return fail(proc::kExitFailed, std::string(e.what()) + "; gave up after 3 new participants");
    spdlog::warn("{}: starting again with a new participant ({} of 3)", e.what(), attempt + 1);
    spdlog::default_logger()->flush();
    // The same command line, with the next attempt's number in place of this one's.
    std::vector<std::string> again;
    for (int k = 0; k < argc; ++k) {
      if (std::string(argv[k]) == "--start-attempt" && k + 1 < argc) {
        ++k;
        continue;
      }
      again.push_back(argv[k]);
    }
    again.insert(again.end(), {"--start-attempt", std::to_string(attempt + 1)});
    std::vector<char*> args;
    for (auto& a : again) args.push_back(a.data());
    args.push_back(nullptr);
    signals.reset();
    ::execv("/proc/self/exe", args.data());
    return fail(proc::kExitFailed, std::string(e.what()) + "; cannot start again: " + std::strerror(errno));
  } catch (const uavcov::dds::PeerSilent& e) {
    return fail(proc::kExitSilent, std::string(e.what()) + " (silent: " + e.who() + ")", e.who());
  } catch (const uavcov::dds::DdsError& e) {
    return fail(proc::kExitFailed, e.what());
  } catch (const uavcov::dds::security::SecurityError& e) {
    return fail(proc::kExitBadInput, e.what());
  } catch (const rec::RecordError& e) {
    return fail(proc::kExitBadInput, e.what());
  } catch (const QTableFileError& e) {
    return fail(proc::kExitBadInput, e.what());
  } catch (const ScenarioError& e) {
    return fail(proc::kExitBadInput, e.what());
  } catch (const FileReadError& e) {
    return fail(proc::kExitBadInput, e.what());
  } catch (const std::invalid_argument& e) {
    return fail(proc::kExitBadInput, e.what());
  } catch (const std::exception& e) {
    return fail(proc::kExitFailed, e.what());
  }
  return proc::kExitBadInput;
}

}  // namespace uavcov::cli
