// Recordings (docs/recording.md): in-process and fleet recordings, read back by the project's
// reader and by Foxglove's own TypeScript readers, checked by replay, and bad input.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "helpers.h"
#include "recording.h"
#include "uavcov/dds/trust.h"

using namespace uavcov;
using test::read_all;
using test::shell;

namespace {
const std::string kBin = UAVCOV_BIN;

std::string tmp_dir(const std::string& name) { return test::fresh_dir("record", name); }

std::string faulted() { return test::source_dir() + "/scenarios/faults/recorded.yaml"; }

// Foxglove's readers (tests/mcap_reader/read.mjs): the whole file decoded.
nlohmann::json foxglove_read(const std::string& file) {
  const std::string dir = test::source_dir() + "/tests/mcap_reader";
  INFO("the test needs `npm ci` in " << dir << " (tools/run-tests.sh runs it)");
  REQUIRE(std::filesystem::exists(dir + "/node_modules/@mcap/core"));
  const auto o = shell("cd " + dir + " && node read.mjs " + file + " 2>&1");
  INFO(o.out.substr(0, 2000));
  REQUIRE(o.status == 0);
  return nlohmann::json::parse(o.out);
}

// trajectory.csv: per tick the agents' positions (x0, y0, x1, y1, ...).
std::map<int, std::vector<double>> trajectory(const std::string& file) {
  std::map<int, std::vector<double>> t;
  std::istringstream in(read_all(file));
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream l(line);
    std::string f[5];
    for (auto& x : f) std::getline(l, x, ',');
    auto& v = t[std::stoi(f[0])];
    v.push_back(std::stod(f[3]));
    v.push_back(std::stod(f[4]));
  }
  return t;
}

// The decoded world states of episode `ep` against a trajectory file, tick by tick.
void same_positions(const nlohmann::json& read, int ep, const std::string& traj_file) {
  const auto traj = trajectory(traj_file);
  REQUIRE(!traj.empty());
  std::size_t seen = 0;
  for (const auto& ws : read["world_states"]) {
    if (ws[0].get<int>() != ep) continue;
    const int tick = ws[1];
    INFO("tick " << tick);
    REQUIRE(traj.count(tick) == 1);
    const std::vector<double> p = ws[2].get<std::vector<double>>();
    REQUIRE(p == traj.at(tick));  // bit for bit: %.17g in the file, CDR doubles in the recording
    ++seen;
  }
  CHECK(seen == traj.size());  // every tick of the episode, the last one included
}

}  // namespace

TEST_CASE("an in-process recording replays identical, and another learner parameter or seed diverges where it does") {
  const std::string d = tmp_dir("inproc");
  const std::string file = d + "/train.mcap";
  const auto t = shell(kBin + " train --algo miq --episodes 4 --json --record " + file);
  REQUIRE(t.status == 0);
  const auto plain = shell(kBin + " train --algo miq --episodes 4 --json");
  // Recording changes nothing.
  CHECK(nlohmann::json::parse(t.out)["q_checksums"] == nlohmann::json::parse(plain.out)["q_checksums"]);
  CHECK(nlohmann::json::parse(t.out)["T_final"] == nlohmann::json::parse(plain.out)["T_final"]);

  auto same = shell(kBin + " replay " + file + " --check 2>&1");
  INFO(same.out);
  CHECK(same.status == 0);
  CHECK(same.out.find("identical: ") == 0);
  CHECK(same.out.find(" of 6 episodes ") != std::string::npos);  // untrained, 4 learning, greedy

  // MI-Q's exploration starts at the first learning episode: the first divergence is there.
  auto other = shell(kBin + " replay " + file + " --check --set miq.p_start=0.3 2>&1");
  INFO(other.out);
  CHECK(other.status == 1);
  CHECK(other.out.find("divergence: topic uavcov_gamma_decision_") == 0);
  CHECK(other.out.find(", episode 1, tick ") != std::string::npos);
  CHECK(other.out.find(", field ") != std::string::npos);
  CHECK(other.out.find("recorded ") != std::string::npos);
  CHECK(other.out.find("in-process ") != std::string::npos);

  // Another seed: other initial positions, named at the first episode's start.
  auto seed = shell(kBin + " replay " + file + " --check --seed 2 2>&1");
  INFO(seed.out);
  CHECK(seed.status == 1);
  CHECK(seed.out.find("divergence: topic uavcov_episode_control, episode 0, tick -1, field starts[0]") == 0);

  auto info = shell(kBin + " record info " + file + " --json");
  REQUIRE(info.status == 0);
  const auto j = nlohmann::json::parse(info.out);
  CHECK(j["source"] == "in-process");
  CHECK(j["episodes"] == 6);
  CHECK(j["truncated"] == false);
  std::filesystem::remove_all(d);
}

TEST_CASE("an in-process recording is read by Foxglove's own readers and its positions are the trajectory file's") {
  const std::string d = tmp_dir("foxglove");
  const std::string file = d + "/ep.mcap";
  REQUIRE(shell(kBin + " episode --scenario " + faulted() + " --out " + d + "/ep --record " + file).status == 0);
  const auto r = foxglove_read(file);
  CHECK(r["compression"] == nlohmann::json::array({"zstd"}));
  CHECK(r["chunks"].get<int>() >= 1);
  CHECK(r["metadata"]["source"] == "in-process");
  CHECK(r["metadata"]["protocol"] == std::to_string(dds::kProtocolVersion));
  // Every channel: raw ones in omgidl and CDR, derived ones in Foxglove's schemas (JSON).
  CHECK(r["channels"]["uavcov_world_state"]["schema"] == "uavcov::msg::WorldStates");
  CHECK(r["channels"]["uavcov_world_state"]["schema_encoding"] == "omgidl");
  CHECK(r["channels"]["/scene"]["schema"] == "foxglove.SceneUpdate");
  CHECK(r["channels"]["/scene"]["encoding"] == "json");
  CHECK(r["channels"]["/log"]["schema"] == "foxglove.Log");
  CHECK(r["channels"]["/episodes"]["count"] == 1);
  same_positions(r, 0, d + "/ep/trajectory.csv");
  CHECK(r["scene_entities"] ==
        nlohmann::json::array({"area", "gamma-cells", "links", "targets", "trails", "uavs"}));
  std::string log;
  for (const auto& l : r["log"]) log += l.get<std::string>() + "\n";
  INFO(log);
  CHECK(log.find("scripted kill (faults.processes): agent 2 at episode 0 tick 180") != std::string::npos);
  CHECK(log.find("agent 2 lost at episode 0 tick 180") != std::string::npos);
  CHECK(log.find(" lost") != std::string::npos);
  CHECK(log.find(" delayed") != std::string::npos);
  std::filesystem::remove_all(d);
}

TEST_CASE("a recording that cannot be written is refused before the run, naming the path and why") {
  const std::string d = tmp_dir("unwritable");
  auto folder = shell(kBin + " episode --record " + d + " 2>&1");
  CHECK(folder.status == 2);
  CHECK(folder.out.find("cannot record to " + d + ": it is a folder") != std::string::npos);
  auto missing = shell(kBin + " episode --record " + d + "/no/such/dir/x.mcap 2>&1");
  CHECK(missing.status == 2);
  CHECK(missing.out.find("No such file or directory") != std::string::npos);
  auto full = shell(kBin + " episode --record /dev/full 2>&1");
  CHECK(full.status == 2);
  CHECK(full.out.find("cannot record to /dev/full: No space left on device") != std::string::npos);
  struct stat st {};
  CHECK(::stat("/dev/full", &st) == 0);  // never removed
  auto launch = shell(kBin + " launch --set security.enabled=false --record " + d + " 2>&1");
  CHECK(launch.status == 2);
  CHECK(launch.out.find("it is a folder") != std::string::npos);
  std::filesystem::remove_all(d);
}

TEST_CASE("replay and record info refuse a file that is not MCAP, a corrupt chunk and another protocol, and read a cut file up to its last complete chunk") {
  const std::string d = tmp_dir("bad");
  const std::string good = d + "/good.mcap";
  REQUIRE(shell(kBin + " train --algo miq --episodes 6 --record " + good + " > /dev/null").status == 0);
  {
    std::ofstream(d + "/text.mcap") << "hello\n";
    auto o = shell(kBin + " replay " + d + "/text.mcap --check 2>&1");
    CHECK(o.status == 2);
    CHECK(o.out.find(d + "/text.mcap: not an MCAP file") != std::string::npos);
    CHECK(shell(kBin + " record info " + d + "/text.mcap 2>&1").status == 2);
  }
  const std::string bytes = read_all(good);
  REQUIRE(bytes.size() > 200000);
  {
    // A byte in the middle of the first chunk's compressed data.
    std::string bad = bytes;
    bad[bytes.size() / 8] = static_cast<char>(bad[bytes.size() / 8] ^ 0x5a);
    std::ofstream(d + "/corrupt.mcap", std::ios::binary) << bad;
    auto o = shell(kBin + " record info " + d + "/corrupt.mcap 2>&1");
    INFO(o.out);
    CHECK(o.status == 2);
    CHECK(o.out.find(d + "/corrupt.mcap: a ") != std::string::npos);
    CHECK((o.out.find("corrupt chunk") != std::string::npos || o.out.find("does not decompress") != std::string::npos));
    CHECK(o.out.find(" at byte ") != std::string::npos);
    CHECK(shell(kBin + " replay " + d + "/corrupt.mcap --check 2>&1").status == 2);
  }
  {
    // Cut as a killed writer leaves it: no footer.
    std::ofstream(d + "/cut.mcap", std::ios::binary) << bytes.substr(0, bytes.size() * 6 / 10);
    auto o = shell(kBin + " record info " + d + "/cut.mcap 2>&1");
    INFO(o.out);
    CHECK(o.status == 0);
    CHECK(o.out.find("TRUNCATED: the file ends inside a record") != std::string::npos);
    auto j = nlohmann::json::parse(shell(kBin + " record info --json " + d + "/cut.mcap").out);
    CHECK(j["truncated"] == true);
    CHECK(j["episodes"].get<int>() >= 1);
    CHECK(j["episodes"].get<int>() < 8);
  }
  {
    // A recording of another protocol version.
    const Scenario s;
    rec::RunInfo info;
    info.source = "in-process";
    info.protocol = dds::kProtocolVersion - 1;
    info.agents = s.agents.count;
    { rec::Recording r(d + "/old.mcap", s, info); }
    auto o = shell(kBin + " replay " + d + "/old.mcap --check 2>&1");
    INFO(o.out);
    CHECK(o.status == 2);
    CHECK(o.out.find("recorded with protocol " + std::to_string(dds::kProtocolVersion - 1) + "; this build reads protocol " +
                     std::to_string(dds::kProtocolVersion)) != std::string::npos);
  }
  std::filesystem::remove_all(d);
}

TEST_CASE("a disk that fills during an in-process run ends the recording with one line and keeps the result") {
  if (::geteuid() != 0) {
    WARN("needs root to mount a small tmpfs: skipped");
    return;
  }
  const std::string d = tmp_dir("full");
  REQUIRE(shell("mount -t tmpfs -o size=96k tmpfs " + d).status == 0);
  const auto o = shell(kBin + " train --algo miq --episodes 6 --json --record " + d + "/run.mcap 2>" + d + ".err");
  const std::string err = read_all(d + ".err");
  const auto info = shell(kBin + " record info --json " + d + "/run.mcap");
  shell("umount " + d);
  INFO(err);
  CHECK(o.status == 1);
  CHECK(err.find("ended early: No space left on device") != std::string::npos);
  const auto j = nlohmann::json::parse(o.out);  // the result, whole
  CHECK(j["episodes"] == 6);
  CHECK(j["recording"]["ok"] == false);
  INFO(info.out);
  CHECK(info.status == 0);
  CHECK(nlohmann::json::parse(info.out)["truncated"] == true);
  std::filesystem::remove_all(d);
  std::filesystem::remove(d + ".err");
}

TEST_CASE("a recording whose final file does not fit keeps its spool, complete, and says it has no derived channels") {
  if (::geteuid() != 0) {
    WARN("needs root to mount a small tmpfs: skipped");
    return;
  }
  // How large the spool and the final file of this run are, on a disk of room enough.
  const std::string d = tmp_dir("finish");
  const std::string roomy = d + "/roomy.mcap";
  const std::string run = "train --algo miq --episodes 6 --json --record ";
  const auto ok = shell(kBin + " " + run + roomy);
  REQUIRE(ok.status == 0);
  const auto j_ok = nlohmann::json::parse(ok.out);
  REQUIRE(j_ok["recording"]["ok"] == true);
  std::uintmax_t final_size = std::filesystem::file_size(roomy);
  // The spool: the raw channels, uncompressed (the final file has the scene's JSON too).
  std::uintmax_t raw = 0;
  {
    const auto info = nlohmann::json::parse(shell(kBin + " record info --json " + roomy).out);
    REQUIRE(info["truncated"] == false);
  }
  rec::read_recording(roomy, [&](const rec::RecordedMessage& m) {
    if (m.encoding == "cdr") raw += m.data.size() + 31 + m.topic.size() / 4;
    return true;
  });
  REQUIRE(raw > 10000);
  // A disk with room for the spool and a part of the final file only.
  const std::string disk = d + "/disk";
  std::filesystem::create_directories(disk);
  const std::uintmax_t room = raw + 64 * 1024 + final_size / 4;
  REQUIRE(shell("mount -t tmpfs -o size=" + std::to_string(room) + " tmpfs " + disk).status == 0);
  const auto o = shell(kBin + " " + run + disk + "/run.mcap 2>" + d + "/err");
  const auto info = shell(kBin + " record info --json " + disk + "/run.mcap");
  const bool part_left = std::filesystem::exists(disk + "/run.mcap.part");
  shell("umount " + disk);
  const std::string err = read_all(d + "/err");
  INFO(err);
  INFO("raw " << raw << " final " << final_size << " room " << room);
  CHECK(o.status == 1);
  CHECK(err.find("has its raw channels complete (uncompressed) but no derived channels") != std::string::npos);
  const auto j = nlohmann::json::parse(o.out);  // the result, whole
  CHECK(j["episodes"] == 6);
  CHECK(j["recording"]["ok"] == false);
  CHECK(j["history"] == j_ok["history"]);
  CHECK(j["q_checksums"] == j_ok["q_checksums"]);
  CHECK_FALSE(part_left);
  INFO(info.out);
  REQUIRE(info.status == 0);
  const auto ji = nlohmann::json::parse(info.out);
  CHECK(ji["truncated"] == false);  // the spool was closed
  CHECK(ji["episodes"] == nlohmann::json::parse(shell(kBin + " record info --json " + roomy).out)["episodes"]);
  bool scene = false, requests = false;
  for (const auto& t : ji["topics"]) {
    scene = scene || t["topic"] == "/scene";
    requests = requests || t["topic"] == "uavcov_decision_request_0";
  }
  CHECK_FALSE(scene);
  CHECK(requests);  // in-process, the requests are samples of their own
  std::filesystem::remove_all(d);
}

TEST_CASE("a faulted fleet run recorded: Foxglove's readers decode it, its positions are the world's, replay says identical", "[dds]") {
  const std::string d = tmp_dir("fleet");
  const std::string file = d + "/run.mcap";
  const int domain = test::free_domain();
  const auto o = shell("timeout 300 " + kBin + " launch " + faulted() + " --json --record " + file + " --out " + d +
                       "/out --domain " + std::to_string(domain) + " 2>" + d + "/launch.err");
  INFO(read_all(d + "/launch.err"));
  REQUIRE(o.status == 0);
  const auto res = nlohmann::json::parse(o.out);
  CHECK(res["recording"]["ok"] == true);
  CHECK(res["recording"]["messages"].get<long>() > 150);
  CHECK(res["made"]["security"] != "off");  // the default: secured, the recorder as 'observer'
  // The same run in-process, file against file.
  const auto in = nlohmann::json::parse(shell(kBin + " episode --json --scenario " + faulted()).out);
  CHECK(res["trajectory_hash"] == in["trajectory_hash"]);

  const auto r = foxglove_read(file);
  CHECK(r["metadata"]["source"] == "fleet");
  CHECK(r["episodes"].size() == 1);
  same_positions(r, 0, d + "/out/episodes/episode-0/trajectory.csv");
  for (const char* t : {"uavcov_decision_request_0", "uavcov_gamma_decision_1", "uavcov_episode_report",
                        "uavcov_episodic_reward", "uavcov_agent_status_1", "uavcov_join_world", "/scene", "/network"})
    CHECK(r["channels"][t]["count"].get<int>() >= 1);
  std::string log;
  for (const auto& l : r["log"]) log += l.get<std::string>() + "\n";
  INFO(log);
  CHECK(log.find("agent 2 lost at episode 0 tick 180") != std::string::npos);

  auto same = shell(kBin + " replay " + file + " --check 2>&1");
  INFO(same.out);
  CHECK(same.status == 0);
  CHECK(same.out.find("identical: ") == 0);
  auto other = shell(kBin + " replay " + file + " --check --set faults.links=[] 2>&1");
  INFO(other.out);
  CHECK(other.status == 1);
  CHECK(other.out.find("divergence: topic ") == 0);
  CHECK(std::filesystem::exists(d + "/out/episodes/episode-0/network.csv"));
  std::filesystem::remove_all(d);
}

TEST_CASE("uavcov record joins a running fleet by hand, and killed mid-run it leaves a readable file that says it is truncated", "[dds]") {
  const std::string d = tmp_dir("byhand");
  const int domain = test::free_domain();
  const std::string D = std::to_string(domain);
  // A plain fleet training long enough to be recorded, then the recorder killed in the middle.
  const auto o = shell(
      "(timeout 300 " + kBin + " launch --set security.enabled=false --train --train-episodes 60 --domain " + D + " --json > " + d +
      "/result.json 2>" + d + "/launch.err &) ; sleep 0.5; (" + kBin + " record --insecure --domain " + D + " --out " + d +
      "/run.mcap --algo miq --set record.every=10 2>" + d + "/record.err & echo $! > " + d +
      "/rec.pid); for i in $(seq 300); do [ -s " + d + "/run.mcap ] && [ $(stat -c %s " + d +
      "/run.mcap) -gt 1100000 ] && break; sleep 0.1; done; kill -9 $(cat " + d + "/rec.pid); "
      "for i in $(seq 1200); do [ -s " + d + "/result.json ] && break; sleep 0.1; done; cat " + d + "/result.json");
  INFO(read_all(d + "/launch.err") + read_all(d + "/record.err"));
  REQUIRE(o.status == 0);
  const auto res = nlohmann::json::parse(o.out);  // the fleet did not notice
  CHECK(res["episodes"] == 60);
  const auto info = shell(kBin + " record info --json " + d + "/run.mcap");
  INFO(info.out);
  REQUIRE(info.status == 0);
  const auto j = nlohmann::json::parse(info.out);
  CHECK(j["truncated"] == true);
  CHECK(j["source"] == "fleet");
  CHECK(j["episodes"].get<int>() >= 1);
  std::filesystem::remove_all(d);
}

TEST_CASE("a long MC-Q training recorded by launch misses no sample and replays identical", "[dds]") {
  const std::string d = tmp_dir("long");
  const std::string file = d + "/train.mcap";
  const int domain = test::free_domain();
  const auto o = shell("timeout 300 " + kBin + " launch --algo mcq --train --train-episodes 60 --json --record " + file +
                       " --domain " + std::to_string(domain) + " 2>" + d + "/launch.err");
  INFO(read_all(d + "/launch.err"));
  REQUIRE(o.status == 0);
  const auto res = nlohmann::json::parse(o.out);
  CHECK(res["recording"]["ok"] == true);
  CHECK(res["recording"]["lost_samples"] == 0);
  const auto info = nlohmann::json::parse(shell(kBin + " record info --json " + file).out);
  CHECK(info["episodes"] == 62);
  CHECK(info["lost_samples"] == 0);
  bool xi = false;
  for (const auto& t : info["topics"]) xi = xi || t["topic"].get<std::string>().rfind("uavcov_xi_query_", 0) == 0;
  CHECK(xi);  // MC-Q's neighbours' questions are on the wire, and in the file
  const auto same = shell(kBin + " replay " + file + " --check 2>&1");
  INFO(same.out);
  CHECK(same.status == 0);
  CHECK(same.out.find("identical: ") == 0);
  CHECK(same.out.find(" of 62 episodes ") != std::string::npos);
  std::filesystem::remove_all(d);
}

// Measured (issue 23): `launch --episodes 400 --record` of the thesis' fleet lost its final
// file. The recorder writes it after the run (for 400 episodes of 3 agents, longer than the
// 5 s launch gave it), and launch killed it half-way: the spool stayed, a 100 MB FILE.part
// beside it. Launch now waits while the final file grows.
TEST_CASE("launch waits for a long run's recording to be written, however long it takes while it grows", "[dds]") {
  const std::string d = tmp_dir("finish");
  const std::string file = d + "/run.mcap";
  const int domain = test::free_domain();
  const auto o = shell("timeout 280 " + kBin + " launch --episodes 400 --json --record " + file + " --domain " +
                       std::to_string(domain) + " 2>" + d + "/launch.err");
  INFO(read_all(d + "/launch.err"));
  REQUIRE(o.status == 0);
  const auto res = nlohmann::json::parse(o.out);
  INFO(res["recording"].dump());
  CHECK(res["recording"]["ok"] == true);
  CHECK(res["recording"]["lost_samples"] == 0);
  // The case this is about: a final file that took longer than the 5 s launch used to allow.
  if (res["recording"].value("finish_s", 0.0) <= 5.0)
    WARN("the final file took " << res["recording"].value("finish_s", 0.0) << " s: this machine did not exercise the wait");
  CHECK(!std::filesystem::exists(file + ".part"));
  const auto info = nlohmann::json::parse(shell(kBin + " record info --json " + file).out);
  CHECK(info["episodes"] == 400);
  CHECK(info["truncated"] == false);
  std::filesystem::remove_all(d);
}

TEST_CASE("replay --publish plays a recording onto a domain, where a recorder records it again, sample for sample", "[dds]") {
  const std::string d = tmp_dir("publish");
  const std::string first = d + "/first.mcap", again = d + "/again.mcap";
  REQUIRE(shell(kBin + " train --algo miq --episodes 3 --record " + first + " > /dev/null").status == 0);
  const std::string D = std::to_string(test::free_domain());
  // The recorder ends by itself once the played run is over (its control's last sample).
  const auto o = shell("(timeout 120 " + kBin + " record --insecure --domain " + D + " --out " + again + " --json > " + d +
                       "/rec.json 2>" + d + "/rec.err &); sleep 1.5; timeout 120 " + kBin + " replay " + first +
                       " --publish --insecure --domain " + D + " --rate 20 2>&1; for i in $(seq 200); do [ -s " + d +
                       "/rec.json ] && grep -q messages " + d + "/rec.json && break; sleep 0.1; done");
  INFO(o.out + read_all(d + "/rec.err"));
  REQUIRE(o.status == 0);
  CHECK(o.out.find("replay: published ") != std::string::npos);
  // Its last line: the recorder saw the played run's last control sample and ended by itself.
  const std::string rec = read_all(d + "/rec.json");
  REQUIRE(rec.find("\"messages\"") != std::string::npos);
  CHECK(nlohmann::json::parse(rec.substr(rec.rfind("{")))["ended"] == "the run is over");
  const auto a = nlohmann::json::parse(shell(kBin + " record info --json " + first).out);
  const auto b = nlohmann::json::parse(shell(kBin + " record info --json " + again).out);
  std::map<std::string, long> ca, cb;
  for (const auto& t : a["topics"])
    if (t["topic"].get<std::string>()[0] != '/') ca[t["topic"]] = t["messages"];
  for (const auto& t : b["topics"])
    if (t["topic"].get<std::string>()[0] != '/') cb[t["topic"]] = t["messages"];
  CHECK(ca == cb);
  CHECK(b["episodes"] == a["episodes"]);
  CHECK(b["T"] == a["T"]);
  std::filesystem::remove_all(d);
}
