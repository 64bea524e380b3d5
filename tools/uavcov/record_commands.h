// `uavcov record`, `uavcov record info` and `uavcov replay` (docs/recording.md).
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "commands.h"
#include "recording.h"

namespace uavcov::cli {

struct RecordArgs {
  int domain = 0;
  std::string out;      // FILE.mcap
  std::string algo;     // the fleet's algorithm, for the metadata ("" when unknown: replay reads the joins)
  std::string command;  // the command line, for the metadata
  bool keep = false;    // go on after the run is over (until stopped)
};
int run_record(const Common& c, const RecordArgs& a);
int run_record_info(const std::string& file, bool json);

struct ReplayArgs {
  std::string file;
  bool check = false;
  bool publish = false;
  int domain = -1;
  double rate = 1.0;
  std::string out;  // with --check: each untrained and greedy episode's files (trajectory, coverage,
                    // network, episode.json), written once the whole recording replayed identical
};
int run_replay(const Common& c, const ReplayArgs& a);

// The scenario a recording was made with: its file's text and the contract as run; with
// --scenario, that file instead; then --set. A scenario that does not load throws, naming it.
Scenario recorded_scenario(const Common& c, const rec::RunInfo& info, const std::string& file);
// A recording's metadata (read_recording's summary), checked: a uavcov recording of this
// build's protocol, else RecordError naming the file.
rec::RunInfo info_of(const rec::RecordingSummary& sum, const std::string& file);

struct ViewArgs {
  std::string file;       // a recording (.mcap), or "" for a live fleet on `domain`
  int domain = -1;
  int port = 8347;        // 0: any free port
  std::string bind = "127.0.0.1";
};
int run_view(const Common& c, const ViewArgs& a);

// The metadata of a recording made by this process.
rec::RunInfo run_info(const Common& c, const Scenario& s, const std::string& source, const std::string& algo,
                      const std::string& command);
// Closes an in-process run's recording: what the result says of it ({file, ok, messages,
// bytes, error}); a recording that failed (a full disk) is said in one line on stderr.
nlohmann::json finish_recording(rec::InProcessRecorder& r);
// The command line of this process, for a recording's metadata.
std::string& command_line();

}  // namespace uavcov::cli
