// `uavcov record`: a passive participant of a fleet (identity "observer": read-only grants
// under DDS Security) that writes every sample of every fleet topic of the topic table into
// an MCAP recording (recording.h). It writes nothing on the bus, so it changes no result;
// started by `launch --record`, the fleet waits for it to match (network.observers) so that
// it misses no sample of the run. During the run it only copies each sample's bytes as they
// came (raw.h) into the recording's spool; the requests and answers the world relays, the
// derived channels and the compression are done when the recording closes.
#include <spdlog/spdlog.h>

#include <sched.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <condition_variable>
#include <deque>
#include <iostream>
#include <mutex>
#include <thread>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "record_commands.h"
#include "recording.h"
#include "uavcov/dds/bus.h"
#include "uavcov/dds/raw.h"
#include "uavcov/dds/security.h"
#include "uavcov/dds/trust.h"

namespace uavcov::cli {
namespace {

std::string file_text(const std::string& path) {
  if (path.empty()) return "";
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Endpoint {
  const dds::TopicSpec* spec;
  int index;
  dds::fdds::DataReader* reader;
  dds::RawSample* buffer;
};

}  // namespace

nlohmann::json finish_recording(rec::InProcessRecorder& in) {
  in.close();
  rec::Recording& r = in.recording();
  nlohmann::json j = {{"file", r.path()}, {"ok", r.ok()}, {"messages", r.messages()}, {"bytes", r.bytes()}};
  if (!r.ok()) {
    j["error"] = r.error();
    std::fprintf(stderr, "uavcov: error: %s (the run's result follows as usual)\n", r.error().c_str());
  }
  return j;
}

std::string& command_line() {
  static std::string line;
  return line;
}

rec::RunInfo run_info(const Common& c, const Scenario& s, const std::string& source, const std::string& algo,
                      const std::string& command) {
  rec::RunInfo info;
  info.source = source;
  info.command = command;
  info.scenario_file = c.scenario;
  info.scenario_text = file_text(c.scenario);
  info.overrides = c.sets;
  if (!c.seed.empty()) info.overrides.push_back("seed=" + c.seed);
  info.contract = contract_values(s);
  info.seed = s.seed;
  info.build = dds::build_id();
  info.protocol = dds::kProtocolVersion;
  info.algo = algo;
  info.agents = s.agents.count;
  info.every = s.record.every;
  return info;
}

int run_record(const Common& c, const RecordArgs& a) {
  const Scenario s = c.load();
  if (a.out.empty()) throw std::invalid_argument("record: give --out FILE.mcap");
  if (s.network.security_enabled) {
    if (s.network.security.empty())
      throw std::invalid_argument(
          "security is on by default (security.enabled): give --set security.dir=DIR (the fleet's folder: launch logs "
          "it; the recorder joins as 'observer', with read-only grants) or --insecure for a fleet without DDS Security");
    dds::security::check(s.network.security, "observer", a.domain);
  }
  rec::Recording recording(a.out, s, run_info(c, s, "fleet", a.algo, a.command));
  dds::Bus bus(a.domain, s.network, "observer");
  std::vector<Endpoint> eps;
  for (const dds::TopicSpec& t : dds::topic_table()) {
    if (!t.fleet) continue;
    for (int i : t.indices(s.agents.count)) {
      // Requests and answers come relayed inside the world's states (uavcov.idl's RelayedSample).
      if (!t.reads(dds::Party::Observer, -1, i)) continue;
      if (t.id == dds::TopicId::WorldView) continue;  // a live viewer's frames follow the wall clock, not the run
      eps.push_back({&t, i, bus.reader(t, i, nullptr, false, dds::raw_type(t)), new dds::RawSample()});
    }
  }
  // The two topics the recorder itself looks into: the world's join (the contract) and the
  // episode control (the end of the run).
  dds::fdds::TypeSupport join_type = dds::topic(dds::TopicId::Join).make_type();
  dds::fdds::TypeSupport control_type = dds::topic(dds::TopicId::Control).make_type();
  msg::Join join;
  msg::EpisodeControl control;
  spdlog::info("recording domain {} ({} topics) to {}", a.domain, eps.size(), a.out);
  if (c.json) std::cout << nlohmann::json{{"ready", true}, {"file", a.out}}.dump() << std::endl;
  const dds::Contract mine = dds::contract_of(s, "recorder", "");
  bool contract_seen = false, run_over = false;
  std::map<eprosima::fastrtps::rtps::GUID_t, std::uint64_t> last_seq;
  std::uint64_t lost = 0;
  std::uint64_t first_ns = 0, last_ns = 0;
  std::string ended;
  auto over_at = std::chrono::steady_clock::time_point{};
  int status = proc::kExitOk;
  // Two threads: this one takes every sample off its readers (their histories, KEEP_LAST, must
  // never fill: a gap is counted and the recording says it is incomplete), and a writer
  // thread, on CPU the fleet leaves idle (SCHED_IDLE), appends them to the spool; a slow disk
  // then makes the queue grow, never the readers' histories.
  struct Item {
    Endpoint* e;
    dds::RawSample* data;
    std::uint64_t log_ns, pub_ns;
  };
  std::mutex mu;
  std::condition_variable cv;
  std::deque<Item> queue;
  bool taking = true;
  std::string write_error;
  std::thread writer([&] {
    sched_param sp{};
    if (::pthread_setschedparam(::pthread_self(), SCHED_IDLE, &sp) != 0)
      spdlog::debug("the recorder's writer thread keeps its priority (SCHED_IDLE refused)");
    for (;;) {
      Item it{};
      {
        std::unique_lock<std::mutex> lock(mu);
        cv.wait(lock, [&] { return !queue.empty() || !taking; });
        if (queue.empty()) return;
        it = queue.front();
        queue.pop_front();
      }
      if (write_error.empty()) {
        recording.raw(*it.e->spec, it.e->index, it.data->cdr.data(), it.data->cdr.size(), it.log_ns, it.pub_ns);
        if (!recording.ok()) {
          std::lock_guard<std::mutex> lock(mu);
          write_error = recording.error();
        }
      }
      delete it.data;
    }
  });
  auto stop_writer = [&] {
    {
      std::lock_guard<std::mutex> lock(mu);
      taking = false;
    }
    cv.notify_all();
    if (writer.joinable()) writer.join();
  };
  try {
    for (;;) {
      bus.check_stop();
      bool any = false;
      for (Endpoint& e : eps) {
        dds::fdds::SampleInfo info;
        while (e.reader->take_next_sample(e.buffer, &info) == ReturnCode_t::RETCODE_OK) {
          if (!info.valid_data) continue;
          any = true;
          // Each writer numbers its samples 1, 2, ...: a gap is samples this recorder never got
          // (it fell so far behind that its reader's history, KEEP_LAST, dropped them).
          {
            const auto& id = info.sample_identity;
            const std::uint64_t seq = static_cast<std::uint64_t>(id.sequence_number().to64long());
            auto [it, fresh] = last_seq.emplace(id.writer_guid(), seq);
            if (!fresh) {
              if (seq > it->second + 1) lost += seq - it->second - 1;
              it->second = std::max(it->second, seq);
            }
          }
          std::uint64_t log_ns = dds::ns_of(info.reception_timestamp);
          const std::uint64_t pub_ns = dds::ns_of(info.source_timestamp);
          if (log_ns == 0) log_ns = pub_ns;
          if (first_ns == 0) first_ns = log_ns;
          last_ns = log_ns;
          const auto& bytes = e.buffer->cdr;
          if (e.spec->id == dds::TopicId::Join && e.index == dds::kSenderWorld && !contract_seen &&
              dds::decode(join_type, bytes.data(), bytes.size(), &join)) {
            // The fleet's own contract: a recorder of another scenario would draw and check
            // another world.
            dds::Contract theirs = dds::contract_of(join);
            dds::Contract me = mine;
            me.build = theirs.build;
            me.algo = theirs.algo;
            const std::string why = dds::contract_mismatch(me, theirs, "the fleet's world");
            if (!why.empty()) throw dds::ContractError("record: " + why + " (give the recorder the fleet's scenario and --set)");
            contract_seen = true;
          }
          if (e.spec->id == dds::TopicId::Control && dds::decode(control_type, bytes.data(), bytes.size(), &control) &&
              control.command() == msg::CONTROL_RUN_OVER) {
            run_over = true;
            over_at = std::chrono::steady_clock::now();
          }
          {
            std::lock_guard<std::mutex> lock(mu);
            if (!write_error.empty()) throw rec::RecordError(write_error);
            queue.push_back({&e, e.buffer, log_ns, pub_ns});
          }
          e.buffer = new dds::RawSample();  // the queued sample is the writer's now
        }
      }
      // The run is over: the agents' last statuses came before; a moment more for stragglers.
      if (run_over && !a.keep && std::chrono::steady_clock::now() - over_at > std::chrono::milliseconds(500)) {
        ended = "the run is over";
        break;
      }
      // The writer is woken once per sweep, and the readers are swept every 20 ms rather than
      // as each sample comes: every wake-up of this process is taken from a fleet that keeps
      // the cores busy (docs/recording.md, "Size and cost"). A history of 1,024 samples per
      // reader holds far more than 20 ms of any fleet's samples.
      if (any) cv.notify_one();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  } catch (const proc::Stopped&) {
    ended = "stopped";
  } catch (const rec::RecordError& e) {
    spdlog::error("{}", e.what());
    std::fprintf(stderr, "uavcov record: error: %s\n", e.what());
    ended = "failed";
    status = proc::kExitFailed;
  } catch (...) {
    stop_writer();
    throw;
  }
  stop_writer();  // every sample taken is written first
  if (!write_error.empty() && status == proc::kExitOk) {
    std::fprintf(stderr, "uavcov record: error: %s\n", write_error.c_str());
    ended = "failed";
    status = proc::kExitFailed;
  }
  for (Endpoint& e : eps) delete e.buffer;
  recording.set_lost(lost);
  const auto closing = std::chrono::steady_clock::now();
  // launch waits for the final file while it grows (FILE.part): a long run's takes a while.
  if (c.json)
    std::cout << nlohmann::json{{"closing", true}, {"spool_bytes", recording.bytes()}, {"part", a.out + ".part"}}.dump()
              << std::endl;
  recording.close();  // the final file: relayed samples unpacked, derived channels, zstd
  const double finish_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - closing).count();
  if (!recording.ok() && status == proc::kExitOk) {
    std::fprintf(stderr, "uavcov record: error: %s\n", recording.error().c_str());
    status = proc::kExitFailed;
  }
  if (lost > 0 && status == proc::kExitOk) {
    std::fprintf(stderr,
                 "uavcov record: error: %llu samples of the run never reached the recorder (it fell behind the fleet "
                 "and its readers' histories dropped them): the recording is incomplete\n",
                 static_cast<unsigned long long>(lost));
    status = proc::kExitFailed;
  }
  nlohmann::json j = {{"file", a.out},
                      {"messages", recording.messages()},
                      {"lost_samples", lost},
                      {"bytes", recording.bytes()},
                      {"duration_s", last_ns > first_ns ? (last_ns - first_ns) * 1e-9 : 0.0},
                      {"ended", ended},
                      {"finish_s", finish_s},
                      {"ok", recording.ok() && status == proc::kExitOk}};
  if (!recording.ok()) j["error"] = recording.error();
  if (c.json)
    std::cout << j.dump() << std::endl;
  else
    std::printf("record: %llu samples, %.1f MB in %s (%s)\n", static_cast<unsigned long long>(recording.messages()),
                recording.bytes() / 1e6, a.out.c_str(), ended.c_str());
  return status;
}

}  // namespace uavcov::cli
