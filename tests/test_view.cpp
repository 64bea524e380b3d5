// `uavcov view` (tools/uavcov/view.cpp): the page of a recording and of a live fleet, loaded in
// headless Chromium (Debian's `chromium`), and its refusals.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "helpers.h"
#include "recording.h"
#include "uavcov/dds/raw.h"
#include "uavcov/dds/topics.h"

using namespace uavcov;
using test::read_all;
using test::shell;

namespace {
const std::string kBin = UAVCOV_BIN;

std::string tmp_dir(const std::string& name) { return test::fresh_dir("view", name); }

// A `uavcov view ARGS` in the background: its URL (from its --json line) and pid; its exit
// status lands in DIR/view.rc.
struct Viewer {
  std::string url;
  int pid = -1;
  std::string dir;
  Viewer(const std::string& d, const std::string& args) : dir(d) {
    const auto o = shell("(" + kBin + " view " + args + " --port 0 --json > " + d + "/view.out 2> " + d +
                         "/view.err; echo $? > " + d + "/view.rc) > /dev/null 2>&1 & echo $!");
    for (int k = 0; k < 200 && url.empty(); ++k) {
      const std::string out = read_all(d + "/view.out");
      if (out.find("\"url\"") != std::string::npos) url = nlohmann::json::parse(out)["url"];
      else std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    // The subshell's pid: the viewer is its only child.
    const auto child = shell("pgrep -P " + std::to_string(std::stoi(o.out)) + " -f 'uavcov view'");
    if (!child.out.empty()) pid = std::stoi(child.out);
  }
  // Ctrl-C: its exit status.
  int stop() {
    if (pid > 0) ::kill(pid, SIGINT);
    for (int k = 0; k < 100; ++k) {
      const std::string rc = read_all(dir + "/view.rc");
      if (!rc.empty()) return std::stoi(rc);
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (pid > 0) ::kill(pid, SIGKILL);
    return -1;
  }
  ~Viewer() {
    if (pid > 0 && read_all(dir + "/view.rc").empty()) ::kill(pid, SIGKILL);
  }
};

// What the page says it drew (its <pre id="probe">), once it has drawn, as headless Chromium
// shows it (tests/browser/page.mjs, over the DevTools protocol); a screenshot when `png` is given.
nlohmann::json probe(const std::string& url, const std::string& png = "") {
  const auto o = shell("cd " + test::source_dir() + "/tests/browser && node page.mjs '" + url + "' 20000 " + png + " 2>&1");
  INFO(o.out);
  if (o.status != 0) return nullptr;
  return nlohmann::json::parse(o.out, nullptr, false);
}

// The recording's positions at (episode, tick), decoded from its raw world states.
std::vector<double> recorded_positions(const std::string& file, std::uint32_t episode, long tick) {
  dds::fdds::TypeSupport type = dds::topic(dds::TopicId::WorldState).make_type();
  msg::WorldStates batch;
  std::vector<double> found;
  rec::read_recording(file, [&](const rec::RecordedMessage& m) {
    if (m.topic != "uavcov_world_state") return true;
    REQUIRE(dds::decode(type, m.data.data(), m.data.size(), &batch));
    for (const msg::WorldState& w : batch.states())
      if (w.header().episode() == episode && w.header().tick() == tick) found = w.positions();
    return found.empty();
  });
  return found;
}
}  // namespace

TEST_CASE("view of a recording: the page headless Chromium loads draws the recording's positions at the tick asked for", "[dds]") {
  const std::string d = tmp_dir("file");
  const std::string file = d + "/run.mcap";
  REQUIRE(shell(kBin + " train --algo miq --episodes 3 --record " + file + " > /dev/null 2>&1").status == 0);
  Viewer v(d, file);
  INFO(read_all(d + "/view.err"));
  REQUIRE(!v.url.empty());
  const auto state = nlohmann::json::parse(shell("curl -s " + v.url + "api/state").out);
  REQUIRE(state["info"]["episodes"].size() == 5);  // untrained, 3 learning, trained
  CHECK(state["info"]["geometry"]["agents"] == 3);
  // The trained test episode, paused at tick 150.
  const std::uint32_t episode = state["info"]["episodes"][4]["episode"];
  const std::string png = d + "/page.png";
  const auto p = probe(v.url + "?episode=" + std::to_string(episode) + "&tick=150", png);
  REQUIRE(p.is_object());
  CHECK(p["episode"] == episode);
  CHECK(p["tick"] == 150);
  const std::vector<double> want = recorded_positions(file, episode, 150);
  REQUIRE(want.size() == 6);
  std::vector<double> got;
  for (const auto& xy : p["positions"]) got.insert(got.end(), {xy[0].get<double>(), xy[1].get<double>()});
  CHECK(got == want);  // exactly: the same doubles through JSON and the page
  CHECK(std::filesystem::exists(png));
  CHECK(std::filesystem::file_size(png) > 20000);  // a drawn page, not a blank one
  CHECK(v.stop() == 0);
  std::filesystem::remove_all(d);
}

TEST_CASE("view refuses a file that is not a recording, a port in use and no source, each in one line with exit 2", "[dds]") {
  const std::string d = tmp_dir("bad");
  {
    std::ofstream(d + "/not.mcap") << "hello";
    const auto o = shell(kBin + " view " + d + "/not.mcap --port 0 2>&1");
    CHECK(o.status == 2);
    CHECK(o.out.find(d + "/not.mcap") != std::string::npos);
  }
  {
    const auto o = shell(kBin + " view --port 0 2>&1");
    CHECK(o.status == 2);
    CHECK(o.out.find("give a recording (FILE.mcap) or --domain D") != std::string::npos);
  }
  {
    const std::string file = d + "/run.mcap";
    REQUIRE(shell(kBin + " episode --record " + file + " > /dev/null 2>&1").status == 0);
    Viewer v(d, file);
    REQUIRE(!v.url.empty());
    const std::string port = v.url.substr(v.url.rfind(':') + 1, v.url.size() - v.url.rfind(':') - 2);
    const auto o = shell(kBin + " view " + file + " --port " + port + " 2>&1");
    CHECK(o.status == 2);
    CHECK(o.out.find("cannot listen on 127.0.0.1:" + port + " (in use?") != std::string::npos);
    CHECK(v.stop() == 0);
  }
  std::filesystem::remove_all(d);
}

TEST_CASE("view --domain watches a live fleet: waiting, then every episode's T as the fleet has it, the last frame, the run's end", "[dds]") {
  const std::string d = tmp_dir("live");
  const std::string D = std::to_string(test::free_domain());
  Viewer v(d, "--domain " + D + " --insecure");
  INFO(read_all(d + "/view.err"));
  REQUIRE(!v.url.empty());
  const auto before = nlohmann::json::parse(shell("curl -s " + v.url + "api/state").out);
  CHECK(before["status"]["state"] == "waiting");
  CHECK(before["status"]["text"] == "waiting for a fleet on domain " + D);
  const auto o = shell("timeout 300 " + kBin + " launch --set security.enabled=false --domain " + D +
                       " --algo miq --train --train-episodes 20 --json 2> " + d + "/launch.err");
  INFO(read_all(d + "/launch.err"));
  REQUIRE(o.status == 0);
  const auto res = nlohmann::json::parse(o.out);
  nlohmann::json state;
  for (int k = 0; k < 100; ++k) {  // the viewer takes its samples every 20 ms
    state = nlohmann::json::parse(shell("curl -s " + v.url + "api/state").out);
    if (state["status"]["state"] == "ended" && state["episodes"].size() == 22) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  CHECK(state["status"]["state"] == "ended");
  REQUIRE(state["episodes"].size() == 22);  // untrained, 20 learning, trained
  CHECK(state["episodes"][0]["T"] == res["T_untrained"]);
  CHECK(state["episodes"][0]["mode"] == "untrained");
  for (int k = 0; k < 20; ++k) CHECK(state["episodes"][k + 1]["T"] == res["history"][k]);
  CHECK(state["episodes"][21]["T"] == res["T_final"]);
  CHECK(state["episodes"][21]["mode"] == "trained");
  // The last frame is the trained episode's end.
  CHECK(state["frame"]["ended"] == true);
  CHECK(state["frame"]["T"] == res["T_final"]);
  CHECK(state["frame"]["episode"] == state["episodes"][21]["episode"]);
  CHECK(state["refused"].empty());
  // The page draws that frame.
  const auto p = probe(v.url, d + "/live.png");
  REQUIRE(p.is_object());
  CHECK(p["tick"] == state["frame"]["tick"]);
  CHECK(p["positions"][0][0] == state["frame"]["pos"][0]);
  CHECK(v.stop() == 0);
  std::filesystem::remove_all(d);
}

TEST_CASE("launch --view: a viewer of the run's own, as 'observer' under DDS Security, sees the secured fleet's episodes", "[dds]") {
  const std::string d = tmp_dir("launch");
  const std::string D = std::to_string(test::free_domain());
  // Long enough (a few seconds) that the viewer, authenticated, hears it during the run.
  shell("(timeout 300 " + kBin + " launch --domain " + D + " --algo miq --train --train-episodes 800 --view 0 --json > " + d +
        "/launch.json 2> " + d + "/launch.err; echo $? > " + d + "/launch.rc) > /dev/null 2>&1 &");
  std::string url;
  nlohmann::json seen;
  for (int k = 0; k < 1200 && read_all(d + "/launch.rc").empty(); ++k) {
    const std::string err = read_all(d + "/launch.err");
    const std::string at = "uavcov launch: watch the run at ";
    if (url.empty() && err.find(at) != std::string::npos) url = err.substr(err.find(at) + at.size(), err.find('\n', err.find(at)) - err.find(at) - at.size());
    if (!url.empty()) {
      const auto o = shell("curl -s " + url + "api/state");
      const auto j = nlohmann::json::parse(o.out, nullptr, false);
      if (j.is_object() && j["episodes"].size() > 0) {
        seen = j;
        break;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  for (int k = 0; k < 3000 && read_all(d + "/launch.rc").empty(); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  INFO(read_all(d + "/launch.err"));
  REQUIRE(read_all(d + "/launch.rc") == "0\n");
  REQUIRE(!url.empty());
  REQUIRE(seen.is_object());
  CHECK(seen["info"]["source"] == "live");
  CHECK(seen["info"]["geometry"]["agents"] == 3);
  CHECK(seen["refused"].empty());
  const auto res = nlohmann::json::parse(read_all(d + "/launch.json"));
  CHECK(res["made"]["security"] == "authenticated");
  // The episodes it saw are the run's, T for T.
  const auto& eps = seen["episodes"];
  CHECK(eps[0]["T"] == res["T_untrained"]);
  for (std::size_t k = 1; k < eps.size() && k <= 800; ++k) CHECK(eps[k]["T"] == res["history"][k - 1]);
  std::filesystem::remove_all(d);
}

TEST_CASE("network.pace keeps a fleet's world to a pace of simulated time, and its result is the unpaced one", "[dds]") {
  const std::string base = "timeout 120 " + kBin + " launch --set security.enabled=false --json --episodes 2";
  const auto fast = shell(base + " 2> /dev/null");
  const auto slow = shell(base + " --set network.pace=400 2> /dev/null");
  REQUIRE(fast.status == 0);
  REQUIRE(slow.status == 0);
  const auto a = nlohmann::json::parse(fast.out), b = nlohmann::json::parse(slow.out);
  CHECK(a["T"] == b["T"]);
  CHECK(a["ticks"] == b["ticks"]);
  REQUIRE(a["runs"].size() == 2);
  for (int k = 0; k < 2; ++k) CHECK(a["runs"][k]["trajectory_hash"] == b["runs"][k]["trajectory_hash"]);
  // A lower bound, not a speed: the world waits at least the simulated time over the pace.
  const double simulated = b["T"][0].get<double>() + b["T"][1].get<double>();
  CHECK(b["run_wall_s"].get<double>() >= 0.95 * simulated / 400);
}
