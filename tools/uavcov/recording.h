// Recordings of runs in MCAP (docs/recording.md): every sample of every fleet topic as the
// CDR its type serializes to (schema encoding omgidl: the project's IDL), beside derived
// channels in Foxglove's own schemas (JSON): the scene (UAVs, targets, trails, r_c links,
// γ cells), log lines for faults, losses and restarts, and T per episode. A fleet's recorder
// (recorder.cpp) and an in-process run (`episode|train --record`) write through the same
// Recording, so their files can be compared message by message (replay.cpp).
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "uavcov/dds/topics.h"
#include "uavcov/engine.h"
#include "uavcov/scenario.h"

namespace uavcov::rec {

// A recording that cannot be written, or a file that is not a readable recording: what and
// where (the file, and the byte offset or record).
class RecordError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The metadata record "uavcov" of a recording: how the run was made.
struct RunInfo {
  std::string source;                  // "fleet" (a recorder on a domain) or "in-process"
  std::string command;                 // the command line of the recording process
  std::string scenario_file;           // as given ("" = the built-in defaults)
  std::string scenario_text;           // the file's text as read ("" = the defaults)
  std::vector<std::string> overrides;  // --set / --seed, in order
  std::vector<std::string> contract;   // "key=value" of every key that can change a result, as run
  std::uint64_t seed = 0;
  std::string build;
  std::uint32_t protocol = 0;
  std::string algo;
  int agents = 0;
  int every = 1;                       // record.every: the scene every k-th tick
};
std::map<std::string, std::string> to_metadata(const RunInfo& r);
RunInfo from_metadata(const std::map<std::string, std::string>& m, const std::string& where);

// The project's IDL, as the omgidl schema of every raw channel.
const std::string& idl_text();

// Writes one recording. The constructor creates the file and writes its header and metadata
// through to the disk: a path that cannot be written (a folder, a missing folder, no
// permission, a full disk) throws RecordError before a run starts. Afterwards a failed
// write (the disk filled up) ends the recording: ok() turns false, error() says why, and
// every later sample is dropped; the file stays readable up to its last complete chunk.
//
// During the run the file is a spool: the raw channels only, in uncompressed chunks, so that
// recording costs the fleet little more than a copy of each sample (docs/recording.md).
// close() then writes the final file beside it (FILE.part): the raw messages again, the
// derived channels drawn from them, zstd; and renames it over the spool. A recorder killed
// during the run leaves the spool, readable up to its last complete chunk; one that cannot
// finish (the disk fills) keeps the spool, complete, and says so in error().
class Recording {
 public:
  Recording(const std::string& path, const Scenario& s, const RunInfo& info);
  ~Recording();
  Recording(const Recording&) = delete;
  Recording& operator=(const Recording&) = delete;

  // One sample (of the topic's generated type) of topic `t`'s `index`: the raw CDR channel
  // and what the derived channels make of it. Times in ns since 1970 (fleet: receive and
  // source time) or of simulated time (in-process).
  void sample(const dds::TopicSpec& t, int index, const void* data, std::uint64_t log_ns, std::uint64_t publish_ns);
  // The same, already serialized (CDR, encapsulation first), as the world relays requests
  // and answers to observers.
  void raw(const dds::TopicSpec& t, int index, const std::uint8_t* cdr, std::size_t size, std::uint64_t log_ns,
           std::uint64_t publish_ns);
  // Closes the spool and writes the final file (idempotent; also the destructor).
  void close();
  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }
  const std::string& path() const { return path_; }
  std::uint64_t messages() const { return messages_; }
  std::uint64_t bytes() const;
  // Samples of the run the recorder knows it never got (gaps in a writer's sequence numbers):
  // written at close in the metadata record "uavcov.end".
  void set_lost(std::uint64_t n) { lost_ = n; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_, error_;
  std::uint64_t messages_ = 0, lost_ = 0;
  bool closed_ = false;
  void fail(const std::string& why);
};

// Reading a recording with the project's own reader of the MCAP specification (the writer is
// the official library; tests also read with Foxglove's TypeScript reader). Chunk CRCs are
// checked; a file that ends early is read up to its last complete chunk and says so.
struct RecordedMessage {
  std::string topic;         // the channel's topic
  std::string encoding;      // "cdr" or "json"
  std::string schema;        // the schema's name ("uavcov::msg::WorldState", "foxglove.SceneUpdate")
  std::uint64_t log_ns = 0, publish_ns = 0;
  std::uint32_t sequence = 0;
  std::vector<std::uint8_t> data;
};
struct RecordingSummary {
  std::map<std::string, std::string> metadata;  // the "uavcov" metadata record
  bool has_metadata = false;
  bool truncated = false;          // no footer: the writer did not close it
  std::uint64_t complete_bytes = 0;  // where the last complete record ends
  std::string truncation;          // what ended it, if truncated
  std::uint64_t chunks = 0;
  std::string library;             // the header's library
  bool has_end = false;            // the "uavcov.end" record: the writer closed the file
  std::uint64_t lost_samples = 0;  // as it says
};
// Reads every message in file order (within a chunk, the writer's order), calling `on`;
// `on` returning false stops early. Throws RecordError, naming the file and the byte
// offset, for a file that is not MCAP, a corrupt chunk (CRC, size, compression) or a record
// that cannot be parsed.
RecordingSummary read_recording(const std::string& path, const std::function<bool(const RecordedMessage&)>& on);

// An in-process run's samples, as the fleet's processes would write them (replay.cpp checks
// a recording against these): an observer of the engine's episodes (EpisodeObserver) plus
// the coordinator's and agents' samples at the end of each episode. `sink` gets each
// sample with its topic, index and simulated time in ns.
class InProcessSamples : public EpisodeObserver {
 public:
  using Sink = std::function<void(const dds::TopicSpec& t, int index, const void* data, std::uint64_t sim_ns)>;
  InProcessSamples(const Scenario& s, const Grid& g, Engine& engine, Sink sink);
  ~InProcessSamples() override;
  void begin(const World& w, EpisodeMode mode) override;
  void killed(int agent, const World& w) override;
  void round(const std::vector<DecisionTask>& tasks, const std::vector<Decision>& decisions,
             const std::vector<const CellSet*>& maps) override;
  void tick(const World& w) override;
  void finished(const EpisodeResult& r, const World& w) override;
  // The run is over: the coordinator's last control sample (CONTROL_RUN_OVER).
  void run_over();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The recording of an in-process run: an InProcessSamples writing to a Recording.
class InProcessRecorder {
 public:
  InProcessRecorder(const std::string& path, const Scenario& s, const Grid& g, Engine& engine, RunInfo info);
  ~InProcessRecorder();
  Recording& recording() { return rec_; }
  // Ends the run's samples (CONTROL_RUN_OVER, as a fleet's coordinator sends) and closes.
  void close() {
    samples_.run_over();
    rec_.close();
  }

 private:
  Recording rec_;
  InProcessSamples samples_;
  Engine& engine_;
};

}  // namespace uavcov::rec
