// The MCAP writer is the official library (third_party/mcap, v2.1.3); the reader below is
// the project's own, written against the MCAP specification (it checks chunk CRCs, which the
// library's reader does not, and says where a file ends early).
#define MCAP_IMPLEMENTATION
#define MCAP_COMPRESSION_NO_LZ4
#include <mcap/writer.hpp>

#include "recording.h"

#include <zstd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <optional>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <sys/stat.h>

#include "recording_assets.h"
#include "uavcov/dds/convert.h"
#include "uavcov/dds/raw.h"
#include "uavcov/dds/trust.h"
#include "uavcov/network.h"

namespace uavcov::rec {
namespace {
using nlohmann::json;

std::string join_lines(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : "\n") + x;
  return s;
}
std::vector<std::string> split_lines(const std::string& s) {
  std::vector<std::string> v;
  std::istringstream in(s);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) v.push_back(line);
  return v;
}

// A file whose every write is checked: the first failure is kept, and everything after it
// is dropped (McapWriter has no error path of its own). Flushed after every chunk, so that a
// recorder killed mid-run leaves its complete chunks on the disk.
class CheckedFile final : public mcap::IWritable {
 public:
  explicit CheckedFile(const std::string& path) : f_(std::fopen(path.c_str(), "wb")) {
    if (!f_) error_ = std::strerror(errno);
  }
  ~CheckedFile() override {
    if (f_) std::fclose(f_);
  }
  void handleWrite(const std::byte* data, uint64_t size) override {
    if (!error_.empty() || !f_) return;
    if (std::fwrite(data, 1, size, f_) != size) error_ = std::strerror(errno);
    size_ += size;
  }
  void end() override {
    flush();
    if (f_ && std::fclose(f_) != 0 && error_.empty()) error_ = std::strerror(errno);
    f_ = nullptr;
  }
  void flush() override {
    if (f_ && error_.empty() && std::fflush(f_) != 0) error_ = std::strerror(errno);
  }
  uint64_t size() const override { return size_; }
  const std::string& error() const { return error_; }

 private:
  std::FILE* f_;
  uint64_t size_ = 0;
  std::string error_;
};

// A UAV's trail in the scene: its last positions (the whole path is in the raw channel).
constexpr std::size_t kTrail = 60;

json stamp_json(std::uint64_t ns) { return {{"sec", ns / 1000000000ULL}, {"nsec", ns % 1000000000ULL}}; }

const char* mode_name(msg::RunMode m) { return uavcov::mode_name(dds::mode_of(m)); }

// The schema of the per-episode channel and of the network channel (JSON schema, for
// Foxglove's plot panel).
const char* kEpisodeSchema = R"({"title":"uavcov.Episode","type":"object","properties":{
"episode":{"type":"integer"},"T":{"type":"number"},"covered":{"type":"boolean"},"ticks":{"type":"integer"},
"trajectory_hash":{"type":"string"},"lost_agents":{"type":"integer"},"lost_exchanges":{"type":"integer"},
"delayed_exchanges":{"type":"integer"}}})";
const char* kNetworkSchema = R"({"title":"uavcov.Network","type":"object","properties":{
"episode":{"type":"integer"},"tick":{"type":"integer"},"time":{"type":"number"},"agents":{"type":"integer"},
"links":{"type":"integer"},"components":{"type":"integer"},"algebraic_connectivity":{"type":"number"},
"pairs_in_range":{"type":"number"},"lost_links":{"type":"integer"},"delayed_links":{"type":"integer"},
"covered_fraction":{"type":"number"}}})";
}  // namespace

const std::string& idl_text() {
  static const std::string t = assets::kIdl;
  return t;
}

std::map<std::string, std::string> to_metadata(const RunInfo& r) {
  return {{"source", r.source},
          {"command", r.command},
          {"scenario_file", r.scenario_file},
          {"scenario", r.scenario_text},
          {"overrides", join_lines(r.overrides)},
          {"contract", join_lines(r.contract)},
          {"seed", std::to_string(r.seed)},
          {"build", r.build},
          {"protocol", std::to_string(r.protocol)},
          {"algo", r.algo},
          {"agents", std::to_string(r.agents)},
          {"every", std::to_string(r.every)}};
}

RunInfo from_metadata(const std::map<std::string, std::string>& m, const std::string& where) {
  auto get = [&](const char* k) {
    auto it = m.find(k);
    if (it == m.end()) throw RecordError(where + ": the metadata record \"uavcov\" has no \"" + k + "\"");
    return it->second;
  };
  auto number = [&](const char* k) {
    const std::string v = get(k);
    std::uint64_t out = 0;
    if (!parse_decimal(v, out)) throw RecordError(where + ": metadata " + k + " = \"" + v + "\" is not a number");
    return out;
  };
  RunInfo r;
  r.source = get("source");
  r.command = get("command");
  r.scenario_file = get("scenario_file");
  r.scenario_text = get("scenario");
  r.overrides = split_lines(get("overrides"));
  r.contract = split_lines(get("contract"));
  r.seed = number("seed");
  r.build = get("build");
  r.protocol = static_cast<std::uint32_t>(number("protocol"));
  r.algo = get("algo");
  r.agents = static_cast<int>(number("agents"));
  r.every = static_cast<int>(number("every"));
  return r;
}

// ---------------------------------------------------------------------------------------
// Writing

struct Recording::Impl {
  Impl(const std::string& path, const Scenario& sc, const RunInfo& in)
      : file(std::make_unique<CheckedFile>(path)), writer(std::make_unique<mcap::McapWriter>()), s(sc),
        grid(sc.area.width, sc.area.height, sc.sensing_radius), info(in) {}
  // During the run: the spool (raw channels, uncompressed); at close, the final file.
  std::unique_ptr<CheckedFile> file;
  std::unique_ptr<mcap::McapWriter> writer;
  std::uint64_t closed_bytes = 0;  // the file's size once closed
  std::uint64_t final_messages = 0;  // the raw messages of the final file
  Scenario s;
  Grid grid;
  RunInfo info;
  std::map<std::string, mcap::SchemaId> schemas;
  std::map<std::string, mcap::ChannelId> channels;
  std::map<mcap::ChannelId, std::uint32_t> sequence;
  std::map<dds::TopicId, dds::fdds::TypeSupport> types;
  std::vector<std::uint8_t> buffer;

  // The derived channels' state.
  std::uint32_t episode = 0;
  bool in_episode = false;
  std::vector<std::deque<std::array<double, 2>>> trails;
  int covered_shown = -1;
  std::vector<std::uint8_t> alive;
  std::set<std::pair<int, int>> bad_links;  // (i << 16 | j, state) shown as lost or delayed
  std::uint64_t last_state_ns = 0;
  std::uint64_t prev_batch_ns = 0;  // the last world-state sample's log time
  std::optional<msg::WorldState> undrawn;  // the last state, when its tick was not drawn
  std::map<int, std::string> joined;  // agent -> "pid@host" first seen in this run

  mcap::ChannelId channel(const std::string& topic, const std::string& encoding, const std::string& schema_name,
                          const std::string& schema_encoding, const std::string& schema_data) {
    auto it = channels.find(topic);
    if (it != channels.end()) return it->second;
    auto sit = schemas.find(schema_name);
    if (sit == schemas.end()) {
      mcap::Schema sc(schema_name, schema_encoding, schema_data);
      writer->addSchema(sc);
      sit = schemas.emplace(schema_name, sc.id).first;
    }
    mcap::Channel ch(topic, encoding, sit->second);
    writer->addChannel(ch);
    return channels.emplace(topic, ch.id).first->second;
  }
  void write(mcap::ChannelId ch, const std::uint8_t* data, std::size_t size, std::uint64_t log_ns,
             std::uint64_t pub_ns) {
    mcap::Message m;
    m.channelId = ch;
    m.sequence = sequence[ch]++;
    m.logTime = log_ns;
    m.publishTime = pub_ns;
    m.data = reinterpret_cast<const std::byte*>(data);
    m.dataSize = size;
    (void)writer->write(m);
  }
  void write_json(const std::string& topic, const char* schema_name, const std::string& schema, const json& j,
                  std::uint64_t ns) {
    const mcap::ChannelId ch = channel(topic, "json", schema_name, "jsonschema", schema);
    const std::string text = j.dump();
    write(ch, reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), ns, ns);
  }
  void log(std::uint64_t ns, int level, const std::string& text) {
    write_json("/log", "foxglove.Log", assets::kLogSchema,
               {{"timestamp", stamp_json(ns)}, {"level", level}, {"message", text}, {"name", "uavcov"}, {"file", ""},
                {"line", 0}},
               ns);
  }

  // Opens `writer` on `file`: the spool uncompressed, the final file zstd; and the metadata.
  void open(bool compressed) {
    mcap::McapWriterOptions opt("uavcov");
    opt.compression = compressed ? mcap::Compression::Zstd : mcap::Compression::None;
    opt.compressionLevel = mcap::CompressionLevel::Fastest;
    opt.chunkSize = 1024 * 1024;
    opt.noChunkCRC = !compressed;  // the spool's cost stays off the fleet; the final file has them
    opt.library = "uavcov " + dds::build_id() + " (mcap C++ " MCAP_LIBRARY_VERSION ")";
    writer->open(*file, opt);
    mcap::Metadata md;
    md.name = "uavcov";
    for (const auto& [k, v] : to_metadata(info)) md.metadata[k] = v;
    (void)writer->write(md);
    file->flush();
  }
  void end(std::uint64_t messages, std::uint64_t lost) {
    mcap::Metadata end;
    end.name = "uavcov.end";
    end.metadata["messages"] = std::to_string(messages);
    end.metadata["lost_samples"] = std::to_string(lost);
    (void)writer->write(end);
    writer->close();
  }
  // The final file from the spool: every raw message again, the derived channels drawn from
  // them, zstd; then renamed over the spool. "" or why not.
  std::string finish(const std::string& path, std::uint64_t lost);

  void derived(const dds::TopicSpec& t, int index, const void* data, std::uint64_t ns);
  void scene(const msg::WorldState& w, std::uint64_t ns, bool force);
  void update_story(const msg::WorldState& w, std::uint64_t ns);
  void draw(const msg::WorldState& w, std::uint64_t ns);
};

Recording::Recording(const std::string& path, const Scenario& s, const RunInfo& info) : path_(path) {
  struct stat st {};
  const bool existed = ::stat(path.c_str(), &st) == 0;
  if (existed && S_ISDIR(st.st_mode))
    throw RecordError("cannot record to " + path + ": it is a folder (give a file, e.g. " + path + "/run.mcap)");
  impl_ = std::make_unique<Impl>(path, s, info);
  if (!impl_->file->error().empty()) throw RecordError("cannot record to " + path + ": " + impl_->file->error());
  impl_->open(false);
  if (!impl_->file->error().empty()) {
    const std::string e = impl_->file->error();
    impl_->writer->terminate();
    impl_.reset();
    // Only a file of this recording's own (never /dev/full or a file that was there).
    if (!existed && ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode)) std::remove(path.c_str());
    throw RecordError("cannot record to " + path + ": " + e);
  }
}

Recording::~Recording() {
  try {
    close();
  } catch (...) {
  }
}

std::uint64_t Recording::bytes() const { return !impl_ ? 0 : closed_ && impl_->closed_bytes ? impl_->closed_bytes : impl_->file->size(); }

void Recording::fail(const std::string& why) {
  if (!error_.empty()) return;
  error_ = "the recording " + path_ + " ended early: " + why + "; it is readable up to its last complete chunk";
}

void Recording::close() {
  if (closed_ || !impl_) return;
  closed_ = true;
  if (!ok()) {
    impl_->writer->terminate();
    return;
  }
  impl_->end(messages_, lost_);
  if (!impl_->file->error().empty()) {
    fail(impl_->file->error());
    return;
  }
  const std::string why = impl_->finish(path_, lost_);
  if (why.empty()) messages_ = impl_->final_messages;
  if (!why.empty())
    error_ = "the recording " + path_ + " has its raw channels complete (uncompressed) but no derived channels: " + why;
}

std::string Recording::Impl::finish(const std::string& path, std::uint64_t lost) {
  const std::string part = path + ".part";
  const std::uint64_t spool_size = file->size();
  file = std::make_unique<CheckedFile>(part);
  if (!file->error().empty()) return "cannot write " + part + ": " + file->error();
  writer = std::make_unique<mcap::McapWriter>();
  schemas.clear();
  channels.clear();
  sequence.clear();
  open(true);
  // Every raw channel's topic, to draw the derived channels from its samples.
  std::map<std::string, std::pair<const dds::TopicSpec*, int>> topics;
  for (const dds::TopicSpec& t : dds::topic_table())
    if (t.fleet)
      for (int i : t.indices(info.agents)) topics[t.name(i)] = {&t, i};
  std::map<dds::TopicId, void*> buffers;
  std::uint64_t written = 0;  // raw messages, the relayed ones on their own
  auto type_of = [&](const dds::TopicSpec& t) -> dds::fdds::TypeSupport& {
    auto tit = types.find(t.id);
    if (tit == types.end()) tit = types.emplace(t.id, t.make_type()).first;
    return tit->second;
  };
  auto buffer_of = [&](const dds::TopicSpec& t) {
    void*& buf = buffers[t.id];
    if (!buf) buf = type_of(t)->createData();
    return buf;
  };
  // A raw message to the final file, and what the derived channels make of it.
  auto put = [&](const dds::TopicSpec& t, int index, const std::string& name, const std::uint8_t* data, std::size_t size,
                 std::uint64_t log_ns, std::uint64_t pub_ns, const void* typed) {
    write(channel(name, "cdr", t.type, "omgidl", idl_text()), data, size, log_ns, pub_ns);
    ++written;
    derived(t, index, typed, log_ns);
  };
  eprosima::fastrtps::rtps::SerializedPayload_t payload;
  std::string why;
  try {
    read_recording(path, [&](const RecordedMessage& r) {
      if (r.encoding != "cdr") return true;
      auto it = topics.find(r.topic);
      if (it == topics.end()) {  // not a topic of this fleet's table: kept as it is
        write(channel(r.topic, "cdr", r.schema, "omgidl", idl_text()), r.data.data(), r.data.size(), r.log_ns, r.publish_ns);
        ++written;
        return file->error().empty();
      }
      const dds::TopicSpec& t = *it->second.first;
      void* buf = buffer_of(t);
      if (!dds::decode(type_of(t), r.data.data(), r.data.size(), buf)) {
        why = "a sample of " + r.topic + " (log time " + std::to_string(r.log_ns) + ") does not decode";
        return false;
      }
      if (t.id != dds::TopicId::WorldState) {
        put(t, it->second.second, r.topic, r.data.data(), r.data.size(), r.log_ns, r.publish_ns, buf);
        return file->error().empty();
      }
      // The requests and answers the world relayed, each to its own channel as it crossed
      // the wire, then the states without them.
      auto& batch = *static_cast<msg::WorldStates*>(buf);
      for (const msg::RelayedSample& x : batch.relayed()) {
        dds::TopicId id{};
        if (!dds::relayed_topic(x.topic(), id) || x.agent() < 0 || x.agent() >= info.agents) {
          why = "a world state sample (log time " + std::to_string(r.log_ns) + ") relays a sample of topic code " +
                std::to_string(x.topic()) + " for agent " + std::to_string(x.agent()) +
                ", no relayed topic of this fleet";
          return false;
        }
        const dds::TopicSpec& rt = dds::topic(id);
        void* rbuf = buffer_of(rt);
        if (!dds::decode(type_of(rt), x.cdr().data(), x.cdr().size(), rbuf)) {
          why = "a relayed sample of " + rt.name(x.agent()) + " (log time " + std::to_string(x.log_ns()) + ") does not decode";
          return false;
        }
        put(rt, x.agent(), rt.name(x.agent()), x.cdr().data(), x.cdr().size(), x.log_ns(), x.publish_ns(), rbuf);
      }
      if (batch.relayed().empty()) {
        put(t, it->second.second, r.topic, r.data.data(), r.data.size(), r.log_ns, r.publish_ns, buf);
      } else {
        batch.relayed().clear();
        dds::fdds::TypeSupport& type = type_of(t);
        const std::uint32_t size = type->getSerializedSizeProvider(buf)();
        if (payload.max_size < size) payload.reserve(size);
        payload.length = 0;
        if (!type->serialize(buf, &payload)) {
          why = "a world state sample could not be written again";
          return false;
        }
        put(t, it->second.second, r.topic, payload.data, payload.length, r.log_ns, r.publish_ns, buf);
      }
      return file->error().empty();
    });
  } catch (const RecordError& e) {
    why = e.what();
  }
  for (auto& [id, buf] : buffers) types[id]->deleteData(buf);
  if (why.empty() && file->error().empty()) end(written, lost);
  if (why.empty()) final_messages = written;
  if (why.empty()) why = file->error();
  if (why.empty() && std::rename(part.c_str(), path.c_str()) != 0) why = std::strerror(errno);
  closed_bytes = file->size();
  if (!why.empty()) {
    writer->terminate();
    std::remove(part.c_str());
    closed_bytes = spool_size;
  }
  return why;
}

void Recording::sample(const dds::TopicSpec& t, int index, const void* data, std::uint64_t log_ns,
                       std::uint64_t publish_ns) {
  if (!ok() || closed_) return;
  Impl& m = *impl_;
  auto tit = m.types.find(t.id);
  if (tit == m.types.end()) tit = m.types.emplace(t.id, t.make_type()).first;
  dds::fdds::TypeSupport& type = tit->second;
  void* d = const_cast<void*>(data);
  const std::uint32_t size = type->getSerializedSizeProvider(d)();
  eprosima::fastrtps::rtps::SerializedPayload_t payload(size);
  if (!type->serialize(d, &payload)) {
    fail("a sample of " + t.name(index) + " could not be serialized");
    return;
  }
  raw(t, index, payload.data, payload.length, log_ns, publish_ns);
}

void Recording::raw(const dds::TopicSpec& t, int index, const std::uint8_t* cdr, std::size_t size, std::uint64_t log_ns,
                    std::uint64_t publish_ns) {
  if (!ok() || closed_) return;
  Impl& m = *impl_;
  const mcap::ChannelId ch = m.channel(t.name(index), "cdr", t.type, "omgidl", idl_text());
  m.write(ch, cdr, size, log_ns, publish_ns);
  ++messages_;
  if (!m.file->error().empty()) {
    fail(m.file->error());
    m.writer->terminate();
  }
}

void Recording::Impl::derived(const dds::TopicSpec& t, int index, const void* data, std::uint64_t ns) {
  switch (t.id) {
    case dds::TopicId::WorldState: {
      const auto& batch = *static_cast<const msg::WorldStates*>(data);
      // The ticks of a sample, drawn at the times they were simulated: the sample's time for
      // its last tick, earlier ones spread back by motion.dt scaled as the fleet ran.
      const std::size_t k = batch.states().size();
      if (k == 0) break;
      const std::uint64_t tick_ns =
          info.source == "in-process" ? static_cast<std::uint64_t>(std::llround(s.motion.dt * 1e9))
          : prev_batch_ns != 0 && ns > prev_batch_ns ? (ns - prev_batch_ns) / k
                                                     : 0;
      prev_batch_ns = ns;
      for (std::size_t i = 0; i < k; ++i) {
        const msg::WorldState& w = batch.states()[i];
        if (!in_episode || w.header().episode() != episode) {  // joined mid-run, or no start recorded
          in_episode = true;
          episode = w.header().episode();
          trails.clear();
          covered_shown = -1;
        }
        const std::uint64_t back = (k - 1 - i) * tick_ns;
        scene(w, ns > back ? ns - back : ns, false);
      }
      break;
    }
    case dds::TopicId::Control: {
      const auto& c = *static_cast<const msg::EpisodeControl*>(data);
      if (c.command() == msg::CONTROL_START) {
        episode = c.header().episode();
        in_episode = true;
        trails.assign(static_cast<std::size_t>(s.agents.count), {});
        covered_shown = -1;
        bad_links.clear();
        alive.clear();
        log(ns, 2,
            "episode " + std::to_string(episode) + " starts (" + mode_name(c.mode()) + ", " +
                std::to_string(c.alive().size()) + " of " + std::to_string(s.agents.count) + " agents)");
      } else if (c.command() == msg::CONTROL_RUN_OVER) {
        log(ns, 2, "the run is over");
      } else if (c.command() == msg::CONTROL_REFUSED) {
        log(ns, 4, "the coordinator refused the fleet: " + std::string(c.reason()));
      }
      break;
    }
    case dds::TopicId::Request: {
      const auto& r = *static_cast<const msg::DecisionRequest*>(data);
      if (r.reason() == msg::REASON_KILLED)
        log(ns, 3,
            "scripted kill (faults.processes): agent " + std::to_string(r.agent()) + " at episode " +
                std::to_string(r.header().episode()) + " tick " + std::to_string(r.header().tick()));
      break;
    }
    case dds::TopicId::Report: {
      const auto& r = *static_cast<const msg::EpisodeReport*>(data);
      if (undrawn) {  // the episode's last tick is always drawn
        const msg::WorldState last = *undrawn;
        scene(last, last_state_ns, true);
      }
      char hash[17];
      std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(r.trajectory_hash()));
      write_json("/episodes", "uavcov.Episode", kEpisodeSchema,
                 {{"episode", r.header().episode()}, {"T", r.T()}, {"covered", r.covered()}, {"ticks", r.ticks()},
                  {"trajectory_hash", hash}, {"lost_agents", r.lost_agents().size() / 3},
                  {"lost_exchanges", r.lost_exchanges()}, {"delayed_exchanges", r.delayed_exchanges()}},
                 ns);
      log(ns, 2,
          "episode " + std::to_string(r.header().episode()) + ": T = " + std::to_string(r.T()) + " s (" +
              (r.covered() ? "covered" : "time-out") + ", " + std::to_string(r.ticks()) + " ticks, " +
              std::to_string(r.lost_exchanges()) + " exchanges lost, " + std::to_string(r.delayed_exchanges()) +
              " delayed)");
      in_episode = false;
      break;
    }
    case dds::TopicId::Join: {
      const auto& j = *static_cast<const msg::Join*>(data);
      if (index < 0) break;
      const std::string who = std::to_string(j.pid()) + "@" + std::string(j.host());
      auto it = joined.find(index);
      if (it == joined.end()) {
        joined.emplace(index, who);
      } else if (it->second != who) {
        log(ns, 3, "agent " + std::to_string(index) + " joins again: a new process (pid " + std::to_string(j.pid()) +
                       " on " + std::string(j.host()) + ") after " + it->second);
        it->second = who;
      }
      break;
    }
    default:
      break;
  }
}

void Recording::Impl::scene(const msg::WorldState& w, std::uint64_t ns, bool force) {
  const int n = static_cast<int>(w.alive().size());
  if (static_cast<int>(w.positions().size()) != 2 * n) return;  // not drawable (the raw channel keeps it)
  if (trails.size() != static_cast<std::size_t>(n)) trails.assign(static_cast<std::size_t>(n), {});
  const long tick = w.header().tick();
  const int every = std::max(1, info.every);
  const bool drawn = force || tick % every == 0;
  undrawn.reset();
  if (!drawn) undrawn = w;
  last_state_ns = ns;
  if (!force) update_story(w, ns);
  if (!drawn) return;
  draw(w, ns);
}

void Recording::Impl::update_story(const msg::WorldState& w, std::uint64_t ns) {
  const int n = static_cast<int>(w.alive().size());
  const long tick = w.header().tick();
  for (int i = 0; i < n; ++i) {
    auto& tr = trails[static_cast<std::size_t>(i)];
    tr.push_back({w.positions()[2 * i], w.positions()[2 * i + 1]});
    if (tr.size() > kTrail) tr.pop_front();
  }
  // Losses and link faults, as log lines when they change.
  if (alive.size() == static_cast<std::size_t>(n))
    for (int i = 0; i < n; ++i)
      if (alive[static_cast<std::size_t>(i)] && !w.alive()[static_cast<std::size_t>(i)])
        log(ns, 3, "agent " + std::to_string(i) + " lost at episode " + std::to_string(episode) + " tick " +
                       std::to_string(tick));
  alive = w.alive();
  std::set<std::pair<int, int>> bad;
  for (std::size_t k = 0; k + 3 <= w.links().size(); k += 3) {
    const int st = w.links()[k + 2];
    if (st != 0) bad.insert({(w.links()[k] << 16) | w.links()[k + 1], st});
  }
  if (bad != bad_links) {
    std::string text;
    for (const auto& [ij, st] : bad)
      text += (text.empty() ? "" : ", ") + std::to_string(ij >> 16) + "-" + std::to_string(ij & 0xffff) +
              (st == 2 ? " lost" : " delayed");
    log(ns, text.empty() ? 2 : 3,
        "episode " + std::to_string(episode) + " tick " + std::to_string(tick) + ": links " +
            (text.empty() ? std::string("all delivered again") : text));
    bad_links = bad;
  }
}

namespace {
// The scene's JSON, written straight into a string: nlohmann::json's tree cost ~350 us a tick
// of a 3-UAV scene (measured with `episode --record`), far more than the fleet's own tick.
class Js {
 public:
  std::string s;
  Js& raw(const char* t) {
    s += t;
    return *this;
  }
  Js& num(double v) {
    char b[32];
    const auto r = std::to_chars(b, b + sizeof b, std::isfinite(v) ? v : 0.0);
    s.append(b, r.ptr);
    return *this;
  }
  Js& vec(double x, double y, double z) {
    raw("{\"x\":").num(x).raw(",\"y\":").num(y).raw(",\"z\":").num(z).raw("}");
    return *this;
  }
  Js& pose(double x, double y, double z) {
    raw("{\"position\":").vec(x, y, z).raw(",\"orientation\":{\"x\":0,\"y\":0,\"z\":0,\"w\":1}}");
    return *this;
  }
  Js& colour(const double c[4]) {
    raw("{\"r\":").num(c[0]).raw(",\"g\":").num(c[1]).raw(",\"b\":").num(c[2]).raw(",\"a\":").num(c[3]).raw("}");
    return *this;
  }
  Js& stamp(std::uint64_t ns) {
    s += "{\"sec\":" + std::to_string(ns / 1000000000ULL) + ",\"nsec\":" + std::to_string(ns % 1000000000ULL) + "}";
    return *this;
  }
  // An entity's head; its primitive arrays follow as `"cubes":[...]` members, then end().
  void begin(const std::string& id, std::uint64_t ns, bool first) {
    if (!first) s += ',';
    raw("{\"timestamp\":").stamp(ns);
    s += ",\"frame_id\":\"area\",\"id\":\"" + id + "\",\"lifetime\":{\"sec\":0,\"nsec\":0},\"frame_locked\":false,\"metadata\":[]";
    have_.clear();
  }
  void array(const char* name) {
    s += ",\"";
    s += name;
    s += "\":[";
    have_.push_back(name);
  }
  void end() {
    for (const char* a : {"arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"}) {
      bool had = false;
      for (const char* h : have_) had = had || std::strcmp(h, a) == 0;
      if (!had) {
        s += ",\"";
        s += a;
        s += "\":[]";
      }
    }
    s += '}';
  }

 private:
  std::vector<const char*> have_;
};

void agent_rgba(int i, bool alive, double a, double out[4]) {
  static const double p[10][3] = {{0.12, 0.47, 0.71}, {1.00, 0.50, 0.05}, {0.17, 0.63, 0.17}, {0.84, 0.15, 0.16},
                                  {0.58, 0.40, 0.74}, {0.55, 0.34, 0.29}, {0.89, 0.47, 0.76}, {0.50, 0.50, 0.50},
                                  {0.74, 0.74, 0.13}, {0.09, 0.75, 0.81}};
  if (!alive) {
    out[0] = out[1] = out[2] = 0.35;
    out[3] = 0.6 * a;
    return;
  }
  const double* c = p[i % 10];
  out[0] = c[0];
  out[1] = c[1];
  out[2] = c[2];
  out[3] = a;
}
}  // namespace

void Recording::Impl::draw(const msg::WorldState& w, std::uint64_t ns) {
  const int n = static_cast<int>(w.alive().size());
  const long tick = w.header().tick();
  int lost_links = 0, delayed_links = 0;
  for (std::size_t k = 0; k + 3 <= w.links().size(); k += 3)
    if (w.links()[k + 2] != 0) (w.links()[k + 2] == 2 ? lost_links : delayed_links)++;
  Js j;
  j.s.reserve(4096);
  j.raw("{\"deletions\":[],\"entities\":[");
  bool first = true;
  const double cw = grid.cell_width(), ch = grid.cell_height();
  if (covered_shown < 0) {
    const double W = grid.width(), H = grid.height(), c[4] = {0.2, 0.2, 0.2, 1};
    j.begin("area", ns, first);
    first = false;
    j.array("lines");
    j.raw("{\"type\":1,\"pose\":").pose(0, 0, 0).raw(",\"thickness\":0.3,\"scale_invariant\":false,\"points\":[");
    j.vec(0, 0, 0).raw(",").vec(W, 0, 0).raw(",").vec(W, H, 0).raw(",").vec(0, H, 0);
    j.raw("],\"color\":").colour(c).raw(",\"colors\":[],\"indices\":[]}]");
    j.end();
  }
  if (w.covered_cells() != covered_shown) {
    CellSet cov(grid.cells());
    if (w.covered().size() == cov.words().size())
      for (std::size_t k = 0; k < cov.words().size(); ++k) cov.words()[k] = w.covered()[k];
    const double on_c[4] = {0.30, 0.69, 0.31, 0.55}, off_c[4] = {0.75, 0.75, 0.75, 0.25};
    j.begin("gamma-cells", ns, first);
    first = false;
    j.array("cubes");
    for (int c = 0; c < grid.cells(); ++c) {
      const Vec2& p = grid.centre(grid.cell(c));
      if (c) j.raw(",");
      j.raw("{\"pose\":").pose(p.x(), p.y(), 0).raw(",\"size\":").vec(cw * 0.96, ch * 0.96, 0.05).raw(",\"color\":");
      j.colour(cov.test(c) ? on_c : off_c).raw("}");
    }
    j.raw("]");
    j.end();
    covered_shown = w.covered_cells();
  }
  double c[4];
  // The UAVs, labelled, grey once lost.
  j.begin("uavs", ns, first);
  first = false;
  j.array("spheres");
  for (int i = 0; i < n; ++i) {
    const bool a = w.alive()[static_cast<std::size_t>(i)] != 0;
    agent_rgba(i, a, 1.0, c);
    if (i) j.raw(",");
    j.raw("{\"pose\":").pose(w.positions()[2 * i], w.positions()[2 * i + 1], 1.0).raw(",\"size\":").vec(2, 2, 2);
    j.raw(",\"color\":").colour(c).raw("}");
  }
  j.raw("]");
  j.array("texts");
  for (int i = 0; i < n; ++i) {
    const bool a = w.alive()[static_cast<std::size_t>(i)] != 0;
    agent_rgba(i, a, 1.0, c);
    if (i) j.raw(",");
    j.raw("{\"pose\":").pose(w.positions()[2 * i], w.positions()[2 * i + 1], 3.0);
    j.raw(",\"billboard\":true,\"font_size\":14,\"scale_invariant\":true,\"color\":").colour(c);
    j.s += ",\"text\":\"UAV " + std::to_string(i) + (a ? "" : " (lost)") + "\"}";
  }
  j.raw("]");
  j.end();
  // Each UAV's next γ point, and a line to it.
  j.begin("targets", ns, false);
  std::string lines;
  j.array("cubes");
  bool any = false;
  Js l;
  for (int i = 0; i < n && i < static_cast<int>(w.next().size()); ++i) {
    const Cell g{w.next()[i].row(), w.next()[i].col()};
    if (!w.alive()[static_cast<std::size_t>(i)] || !grid.contains(g)) continue;
    const Vec2& gp = grid.centre(g);
    agent_rgba(i, true, 0.8, c);
    if (any) {
      j.raw(",");
      l.raw(",");
    }
    any = true;
    j.raw("{\"pose\":").pose(gp.x(), gp.y(), 0.2).raw(",\"size\":").vec(1.2, 1.2, 0.4).raw(",\"color\":").colour(c).raw("}");
    agent_rgba(i, true, 0.5, c);
    l.raw("{\"type\":0,\"pose\":").pose(0, 0, 0).raw(",\"thickness\":0.1,\"scale_invariant\":false,\"points\":[");
    l.vec(w.positions()[2 * i], w.positions()[2 * i + 1], 1.0).raw(",").vec(gp.x(), gp.y(), 0.2);
    l.raw("],\"color\":").colour(c).raw(",\"colors\":[],\"indices\":[]}");
  }
  j.raw("]");
  j.array("lines");
  j.s += l.s;
  j.raw("]");
  j.end();
  // Trails: the last positions of each UAV (every tick drawn; the whole path is in the raw channel).
  j.begin("trails", ns, false);
  j.array("lines");
  for (int i = 0; i < n; ++i) {
    agent_rgba(i, w.alive()[static_cast<std::size_t>(i)] != 0, 0.7, c);
    if (i) j.raw(",");
    j.raw("{\"type\":0,\"pose\":").pose(0, 0, 0).raw(",\"thickness\":0.25,\"scale_invariant\":false,\"points\":[");
    bool f = true;
    if (static_cast<std::size_t>(i) < trails.size())
      for (const auto& q : trails[static_cast<std::size_t>(i)]) {
        if (!f) j.raw(",");
        f = false;
        j.vec(q[0], q[1], 0.5);
      }
    j.raw("],\"color\":").colour(c).raw(",\"colors\":[],\"indices\":[]}");
  }
  j.raw("]");
  j.end();
  // The r_c links: blue delivered, orange delayed, red lost (the link filter's verdict).
  j.begin("links", ns, false);
  j.array("lines");
  const double ok_c[4] = {0.2, 0.6, 0.9, 0.6}, late_c[4] = {1.0, 0.6, 0.0, 1}, lost_c[4] = {0.85, 0.1, 0.1, 1};
  j.raw("{\"type\":2,\"pose\":").pose(0, 0, 0).raw(",\"thickness\":0.2,\"scale_invariant\":false,\"points\":[");
  Js cols;
  bool f = true;
  for (std::size_t k = 0; k + 3 <= w.links().size(); k += 3) {
    const int a = w.links()[k], b = w.links()[k + 1], st = w.links()[k + 2];
    if (a < 0 || b < 0 || a >= n || b >= n) continue;
    const double* lc = st == 2 ? lost_c : st == 1 ? late_c : ok_c;
    if (!f) {
      j.raw(",");
      cols.raw(",");
    }
    f = false;
    j.vec(w.positions()[2 * a], w.positions()[2 * a + 1], 1.0).raw(",").vec(w.positions()[2 * b], w.positions()[2 * b + 1], 1.0);
    cols.colour(lc).raw(",").colour(lc);
  }
  j.raw("],\"color\":").colour(ok_c).raw(",\"colors\":[");
  j.s += cols.s;
  j.raw("],\"indices\":[]}]");
  j.end();
  j.raw("]}");
  write(channel("/scene", "json", "foxglove.SceneUpdate", "jsonschema", assets::kSceneUpdateSchema),
        reinterpret_cast<const std::uint8_t*>(j.s.data()), j.s.size(), ns, ns);
  // The network's story, at the drawn ticks.
  std::vector<Vec2> p(static_cast<std::size_t>(n));
  std::vector<char> al(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    p[static_cast<std::size_t>(i)] = Vec2(w.positions()[2 * i], w.positions()[2 * i + 1]);
    al[static_cast<std::size_t>(i)] = static_cast<char>(w.alive()[static_cast<std::size_t>(i)]);
  }
  const GraphMetrics g = graph_metrics(p, al, s.comm_radius);
  Js nj;
  nj.s = "{\"episode\":" + std::to_string(episode) + ",\"tick\":" + std::to_string(tick) + ",\"time\":";
  nj.num(w.time()).raw(",\"agents\":");
  nj.s += std::to_string(g.agents) + ",\"links\":" + std::to_string(g.links) + ",\"components\":" +
          std::to_string(g.components) + ",\"algebraic_connectivity\":";
  nj.num(g.algebraic_connectivity).raw(",\"pairs_in_range\":").num(g.pairs_in_range);
  nj.s += ",\"lost_links\":" + std::to_string(lost_links) + ",\"delayed_links\":" + std::to_string(delayed_links) +
          ",\"covered_fraction\":";
  nj.num(static_cast<double>(w.covered_cells()) / grid.cells()).raw("}");
  write(channel("/network", "json", "uavcov.Network", "jsonschema", kNetworkSchema),
        reinterpret_cast<const std::uint8_t*>(nj.s.data()), nj.s.size(), ns, ns);
}

// ---------------------------------------------------------------------------------------
// Reading (the MCAP specification, https://mcap.dev/spec)

namespace {
constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

struct Cursor {
  const std::uint8_t* p;
  std::size_t n, at = 0;
  const std::string* where;
  std::uint64_t base;  // the file offset of p[0], for messages
  [[noreturn]] void fail(const std::string& what) const {
    throw RecordError(*where + ": " + what + " at byte " + std::to_string(base + at));
  }
  void need(std::size_t k) const {
    if (n - at < k) fail("a record ends early");
  }
  std::uint8_t u8() { need(1); return p[at++]; }
  std::uint16_t u16() { need(2); std::uint16_t v; std::memcpy(&v, p + at, 2); at += 2; return v; }
  std::uint32_t u32() { need(4); std::uint32_t v; std::memcpy(&v, p + at, 4); at += 4; return v; }
  std::uint64_t u64() { need(8); std::uint64_t v; std::memcpy(&v, p + at, 8); at += 8; return v; }
  std::string str() {
    const std::uint32_t k = u32();
    need(k);
    std::string v(reinterpret_cast<const char*>(p + at), k);
    at += k;
    return v;
  }
  std::map<std::string, std::string> map() {
    const std::uint32_t k = u32();
    need(k);
    const std::size_t end = at + k;
    std::map<std::string, std::string> m;
    while (at < end) {
      std::string key = str();
      m[key] = str();
    }
    if (at != end) fail("a map's entries overrun it");
    return m;
  }
};

struct ReadState {
  std::map<std::uint16_t, std::pair<std::string, std::string>> schemas;  // id -> (name, encoding)
  struct Chan {
    std::string topic, encoding, schema;
  };
  std::map<std::uint16_t, Chan> channels;
  bool stop = false;
};

// The records of the data section (or of a chunk): schemas, channels, messages, metadata.
void read_records(Cursor c, ReadState& st, RecordingSummary& sum, bool in_chunk,
                  const std::function<bool(const RecordedMessage&)>& on, bool& data_end, bool& footer) {
  while (c.at < c.n && !st.stop) {
    const std::size_t start = c.at;
    if (c.n - c.at < 9) {
      if (in_chunk) c.fail("a chunk's record ends early");
      sum.truncated = true;
      sum.truncation = "the file ends inside a record header at byte " + std::to_string(c.base + c.at);
      return;
    }
    const std::uint8_t op = c.u8();
    const std::uint64_t len = c.u64();
    if (len > c.n - c.at) {
      if (in_chunk) c.fail("a chunk's record of " + std::to_string(len) + " bytes overruns the chunk");
      sum.truncated = true;
      sum.truncation = "the file ends inside a record of " + std::to_string(len) + " bytes that starts at byte " +
                       std::to_string(c.base + start);
      return;
    }
    Cursor r{c.p + c.at, static_cast<std::size_t>(len), 0, c.where, c.base + c.at};
    c.at += static_cast<std::size_t>(len);
    switch (op) {
      case 0x03: {  // Schema
        const std::uint16_t id = r.u16();
        std::string name = r.str(), enc = r.str();
        st.schemas[id] = {name, enc};
        break;
      }
      case 0x04: {  // Channel
        const std::uint16_t id = r.u16(), schema = r.u16();
        std::string topic = r.str(), enc = r.str();
        auto sit = st.schemas.find(schema);
        if (schema != 0 && sit == st.schemas.end()) r.fail("channel " + topic + " names schema " + std::to_string(schema) + ", never defined");
        st.channels[id] = {topic, enc, schema == 0 ? "" : sit->second.first};
        break;
      }
      case 0x05: {  // Message
        const std::uint16_t ch = r.u16();
        auto it = st.channels.find(ch);
        if (it == st.channels.end()) r.fail("a message on channel " + std::to_string(ch) + ", never defined");
        RecordedMessage m;
        m.sequence = r.u32();
        m.log_ns = r.u64();
        m.publish_ns = r.u64();
        m.topic = it->second.topic;
        m.encoding = it->second.encoding;
        m.schema = it->second.schema;
        m.data.assign(r.p + r.at, r.p + r.n);
        if (!on(m)) st.stop = true;
        break;
      }
      case 0x06: {  // Chunk
        if (in_chunk) r.fail("a chunk inside a chunk");
        r.u64();
        r.u64();
        const std::uint64_t size = r.u64();
        const std::uint32_t crc = r.u32();
        const std::string compression = r.str();
        const std::uint64_t clen = r.u64();
        r.need(static_cast<std::size_t>(clen));
        if (size > (std::uint64_t{1} << 34)) r.fail("a chunk of " + std::to_string(size) + " bytes uncompressed");
        std::vector<std::uint8_t> buf;
        const std::uint8_t* data = r.p + r.at;
        if (compression == "zstd") {
          buf.resize(static_cast<std::size_t>(size));
          const std::size_t got = ZSTD_decompress(buf.data(), buf.size(), data, static_cast<std::size_t>(clen));
          if (ZSTD_isError(got) || got != size)
            r.fail(std::string("a zstd chunk that does not decompress (") +
                   (ZSTD_isError(got) ? ZSTD_getErrorName(got) : "wrong size") + ")");
          data = buf.data();
        } else if (!compression.empty()) {
          r.fail("a chunk compressed with \"" + compression + "\", which this reader does not know");
        } else if (clen != size) {
          r.fail("an uncompressed chunk whose sizes differ");
        }
        if (crc != 0) {
          const std::uint32_t got = mcap::internal::crc32Final(mcap::internal::crc32Update(
              mcap::internal::CRC32_INIT, reinterpret_cast<const std::byte*>(data), static_cast<std::size_t>(size)));
          if (got != crc) r.fail("a corrupt chunk (its CRC is " + std::to_string(got) + ", the chunk says " + std::to_string(crc) + ")");
        }
        ++sum.chunks;
        Cursor inner{data, static_cast<std::size_t>(size), 0, c.where, r.base};
        read_records(inner, st, sum, true, on, data_end, footer);
        break;
      }
      case 0x0C: {  // Metadata
        std::string name = r.str();
        auto m = r.map();
        if (name == "uavcov") {
          sum.metadata = std::move(m);
          sum.has_metadata = true;
        } else if (name == "uavcov.end") {
          sum.has_end = true;
          std::uint64_t v = 0;
          if (m.count("lost_samples") && parse_decimal(m["lost_samples"], v)) sum.lost_samples = v;
        }
        break;
      }
      case 0x0F:  // Data End: the summary section follows (no messages)
        data_end = true;
        break;
      case 0x02:  // Footer
        footer = true;
        break;
      case 0x01:
        r.fail("a second header");
      default:
        break;  // indexes, statistics, attachments: not needed
    }
    if (!in_chunk) sum.complete_bytes = c.base + c.at;
    if (footer) return;
  }
}
}  // namespace

RecordingSummary read_recording(const std::string& path, const std::function<bool(const RecordedMessage&)>& on) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw RecordError(path + ": " + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) throw RecordError(path + ": a folder, not a recording");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RecordError(path + ": cannot be read: " + std::strerror(errno));
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic, 8) != 0)
    throw RecordError(path + ": not an MCAP file (its first 8 bytes are not MCAP's magic)");
  RecordingSummary sum;
  Cursor c{bytes.data() + 8, bytes.size() - 8, 0, &path, 8};
  if (c.n < 9 || c.p[0] != 0x01) c.fail("no header record");
  c.u8();
  const std::uint64_t hlen = c.u64();
  c.need(static_cast<std::size_t>(hlen));
  Cursor h{c.p + c.at, static_cast<std::size_t>(hlen), 0, &path, 8 + c.at};
  const std::string profile = h.str();
  sum.library = h.str();
  (void)profile;
  c.at += static_cast<std::size_t>(hlen);
  sum.complete_bytes = 8 + c.at;
  Cursor rest{c.p + c.at, c.n - c.at, 0, &path, 8 + c.at};
  ReadState state;
  bool data_end = false, footer = false;
  read_records(rest, state, sum, false, on, data_end, footer);
  if (state.stop) return sum;
  if (!footer && !sum.truncated) {
    sum.truncated = true;
    sum.truncation = "the file ends at byte " + std::to_string(bytes.size()) + " without MCAP's footer";
  }
  if (footer && (bytes.size() < 8 || std::memcmp(bytes.data() + bytes.size() - 8, kMagic, 8) != 0)) {
    sum.truncated = true;
    sum.truncation = "the footer is not followed by MCAP's closing magic";
  }
  return sum;
}

// ---------------------------------------------------------------------------------------
// In-process samples

struct InProcessSamples::Impl {
  Impl(const Scenario& sc, const Grid& gr, Engine& e, Sink k) : s(sc), g(gr), engine(e), sink(std::move(k)) {}
  const Scenario& s;
  const Grid& g;
  Engine& engine;
  Sink sink;
  std::uint64_t run = 1;  // the in-process run's id (a fleet's is random: never compared)
  std::uint32_t episode = 0;
  std::uint64_t t0 = 0;  // the episode's start in simulated ns: episodes follow each other
  std::uint64_t next_t0 = 0;
  dds::StateBatch states;
  std::uint64_t at(int tick) const {
    return t0 + static_cast<std::uint64_t>(std::llround(tick * s.motion.dt * 1e9));
  }
  template <dds::TopicId Id>
  void put(typename dds::TopicType<Id>::Msg& m, int index, int tick) {
    sink(dds::topic(Id), index, &m, at(tick < 0 ? 0 : tick));
  }
};

InProcessSamples::InProcessSamples(const Scenario& s, const Grid& g, Engine& engine, Sink sink)
    : impl_(std::make_unique<Impl>(s, g, engine, std::move(sink))) {}
InProcessSamples::~InProcessSamples() = default;

void InProcessSamples::begin(const World& w, EpisodeMode mode) {
  Impl& m = *impl_;
  m.episode = static_cast<std::uint32_t>(w.episode());
  m.t0 = m.next_t0;
  msg::EpisodeControl c;
  c.header(dds::stamp(m.run, m.episode, -1, dds::kSenderCoordinator));
  c.command(msg::CONTROL_START);
  c.mode(dds::mode_msg(mode));
  std::vector<double> v;
  for (const Vec2& p : w.positions()) v.insert(v.end(), {p.x(), p.y()});
  c.starts(v);
  std::vector<std::int16_t> alive;
  for (int i = 0; i < w.agents(); ++i)
    if (w.alive(i)) alive.push_back(static_cast<std::int16_t>(i));
  c.alive(alive);
  c.learned(m.engine.agent(0).learned());
  m.put<dds::TopicId::Control>(c, -1, 0);
}

void InProcessSamples::killed(int agent, const World& w) {
  Impl& m = *impl_;
  msg::DecisionRequest r;
  r.header(dds::stamp(m.run, m.episode, w.tick(), dds::kSenderWorld));
  r.agent(static_cast<std::int16_t>(agent));
  r.reason(msg::REASON_KILLED);
  m.put<dds::TopicId::Request>(r, agent, w.tick());
}

void InProcessSamples::round(const std::vector<DecisionTask>& tasks, const std::vector<Decision>& decisions,
                             const std::vector<const CellSet*>& maps) {
  Impl& m = *impl_;
  for (std::size_t k = 0; k < tasks.size(); ++k) {
    const int tick = tasks[k].request.tick;
    msg::DecisionRequest r;
    r.header(dds::stamp(m.run, m.episode, tick, dds::kSenderWorld));
    dds::request_msg(tasks[k], r);
    m.put<dds::TopicId::Request>(r, tasks[k].agent, tick);
  }
  for (std::size_t k = 0; k < tasks.size(); ++k) {
    if (decisions[k].lost || maps[k] == nullptr) continue;
    const int tick = tasks[k].request.tick;
    msg::GammaDecision d;
    d.header(dds::stamp(m.run, m.episode, tick, static_cast<std::int16_t>(tasks[k].agent)));
    dds::decision_msg(decisions[k], *maps[k], tasks[k].request.round, d);
    m.put<dds::TopicId::Decision>(d, tasks[k].agent, tick);
  }
}

void InProcessSamples::tick(const World& w) {
  Impl& m = *impl_;
  if (m.states.add(w, m.g, m.run, m.episode)) {
    m.put<dds::TopicId::WorldState>(m.states.sample(), -1, w.tick());
    m.states.clear();
  }
}

void InProcessSamples::finished(const EpisodeResult& r, const World& w) {
  Impl& m = *impl_;
  const int last = r.ticks - 1;
  if (!m.states.empty()) {  // the episode's last states, as the world sends them before its report
    m.put<dds::TopicId::WorldState>(m.states.sample(), -1, last);
    m.states.clear();
  }
  msg::EpisodeReport rep;
  rep.header(dds::stamp(m.run, m.episode, last, dds::kSenderWorld));
  dds::report_msg(r, w, rep);
  m.put<dds::TopicId::Report>(rep, -1, last);
  std::vector<std::int16_t> learners;
  std::vector<std::vector<int>> nb;
  for (int i = 0; i < w.agents(); ++i) {
    nb.push_back(w.neighbours(i));
    if (w.alive(i)) learners.push_back(static_cast<std::int16_t>(i));
  }
  msg::EpisodicReward rw;
  rw.header(dds::stamp(m.run, m.episode, last, dds::kSenderCoordinator));
  rw.R(r.R);
  rw.T(r.T);
  rw.ticks(r.ticks);
  rw.final_neighbours(dds::neighbours_msg(nb));
  rw.learners(learners);
  m.put<dds::TopicId::Reward>(rw, -1, last);
  for (std::int16_t i : learners) {
    const AgentCore& a = m.engine.agent(i);
    msg::AgentStatus st;
    st.header(dds::stamp(m.run, m.episode, last, i));
    st.kind(msg::STATUS_LEARNED);
    st.learned(a.learned());
    st.q_entries(a.entries());
    st.q_checksum(a.checksum());
    m.put<dds::TopicId::Status>(st, i, last);
  }
  m.next_t0 = m.at(last) + 1000000000ULL;  // a second of simulated time between episodes
}

void InProcessSamples::run_over() {
  Impl& m = *impl_;
  msg::EpisodeControl c;
  c.header(dds::stamp(m.run, m.episode + 1, -1, dds::kSenderCoordinator));
  c.command(msg::CONTROL_RUN_OVER);
  m.sink(dds::topic(dds::TopicId::Control), -1, &c, m.next_t0);
}

InProcessRecorder::InProcessRecorder(const std::string& path, const Scenario& s, const Grid& g, Engine& engine,
                                     RunInfo info)
    : rec_(path, s, info),
      samples_(s, g, engine,
               [this](const dds::TopicSpec& t, int index, const void* data, std::uint64_t ns) {
                 rec_.sample(t, index, data, ns, ns);
               }),
      engine_(engine) {
  engine_.set_observer(&samples_);
}

InProcessRecorder::~InProcessRecorder() { engine_.set_observer(nullptr); }

}  // namespace uavcov::rec
