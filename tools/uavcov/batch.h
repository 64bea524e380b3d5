// Scenario batches (docs/batches.md): a base scenario, a grid of overrides, seeds and
// initial conditions; run on a pool of worker processes, resumable, shardable, merged.
#pragma once
#include <array>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace uavcov::cli {

// How a job runs: a batch file's settings, or one of its `parts`.
struct JobKind {
  std::string part;                  // the part's name; "" in a batch without parts
  std::string base;                  // the base scenario, as given (relative to the batch file's folder)
  std::string base_path;             // resolved
  std::string mode = "episodes";     // episodes | train | curve | trajectory
  std::string runner = "inprocess";  // inprocess | fleet
  int inits = 1;                     // initial conditions per job (episodes, train)
  long episodes = 0;                 // training episodes (train, curve, trajectory); 0: the scenario's N_T
};

struct BatchJob {
  std::string id;                                       // 16 hex digits of a hash of `key`
  std::string key;                                      // "algo=mcq|comm.radius=10|seed=1" ("part=P|..." with parts)
  std::string algo;
  std::string seed;                                     // decimal
  std::vector<std::pair<std::string, std::string>> sets;  // the overrides of its grid point, in file order
  // Overrides a `when` rule adds to some grid points only (e.g. MC-Q's c1_T at r_c = 10 m):
  // run with the job, shown with its rows, not a swept key.
  std::vector<std::pair<std::string, std::string>> adjusted;
  std::size_t kind = 0;                                 // into Batch::kinds
  std::array<double, 2> area{};                         // its scenario's area (m) and r_c, for the rows
  double comm_radius = 0;
};

// A paired comparison the batch writes beside its summary (the top-level `compare:` list):
// `uavcov compare DIR --against AGAINST --by BY`, or `uavcov compare DIR:A DIR:B --by BY`.
struct BatchCompare {
  std::string against, a, b;    // selections of the batch's own rows (KEY=VALUE,...)
  std::vector<std::string> by;
  std::string where;            // file:line:col of the entry
};

struct Batch {
  std::string file;            // the batch file
  std::vector<JobKind> kinds;  // one, or one per part
  std::vector<BatchJob> jobs;  // every job of the batch, in a stable order
  std::vector<BatchCompare> compares;  // paired comparisons for compare.md / compare.json (not part of the hash)
  std::string hash;            // of the expanded job list and the settings: shards of one batch share it
  const JobKind& kind(const BatchJob& j) const { return kinds[j.kind]; }
};

// Reads and expands a batch file; every job's scenario is loaded once, so that a bad key or
// value is refused (file:line:col and key) before anything runs. Throws ScenarioError.
Batch load_batch(const std::string& file);

// The jobs of shard `i` of `n` (1-based): a stable slice by job id, disjoint across shards.
bool in_shard(const BatchJob& j, int i, int n);

struct BatchArgs {
  std::string file, out;
  int jobs = 0;            // worker processes (0: one per core)
  int shard_i = 1, shard_n = 1;
  std::vector<std::string> merge_dirs;
};
int run_batch(const BatchArgs& a);
// Whether a row of a batch's runs.jsonl carries the check its batch (of hash `batch_hash`)
// wrote with it: a row edited since, or of another batch, does not.
bool row_check_ok(const std::string& batch_hash, const nlohmann::json& row);
int run_batch_merge(const BatchArgs& a);

}  // namespace uavcov::cli
