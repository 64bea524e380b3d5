// `uavcov view`: one page in the browser (docs/guide.md, "Watching a fleet"), served by a small
// embedded HTTP server (Debian's cpp-httplib) on 127.0.0.1. Two sources:
//   - a live fleet on a domain: a passive participant (identity "observer", read-only grants
//     under DDS Security) reading the world's frames (uavcov_world_view: best effort, the last
//     one, at most 20 a second: a viewer that falls behind drops frames, never the fleet), the
//     episode control (modes, the run's end), the episode reports (T per episode) and the
//     heartbeats (a fleet gone silent); pushed to the page as server-sent events;
//   - a recording (.mcap): its world states, every tick, and its agents' answers (their own
//     γ-maps), played by the page with play / pause / speed / a timeline.
// Every sample is checked against the area it claims before it reaches the page; one that
// does not fit is refused and counted (the page shows the count).
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <iostream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "record_commands.h"
#include "uavcov/dds/bus.h"
#include "uavcov/dds/inbox.h"
#include "uavcov/dds/raw.h"
#include "uavcov/dds/security.h"
#include "uavcov/dds/trust.h"
#include "uavcov/grid.h"
#include "view_page.h"

// Last: cpp-httplib's system headers define names (on Linux) that break Eigen's templates
// when included before them.
#include <httplib.h>

namespace uavcov::cli {
namespace {
using nlohmann::json;

// The area a source draws: from the world's frames (live) or the recording's scenario.
struct Geometry {
  double width = 0, height = 0, comm_radius = 0, t_min = 0;
  int rows = 0, cols = 0, agents = 0;
  bool operator==(const Geometry& o) const {
    return width == o.width && height == o.height && comm_radius == o.comm_radius && t_min == o.t_min &&
           rows == o.rows && cols == o.cols && agents == o.agents;
  }
  json to_json() const {
    return {{"width", width}, {"height", height}, {"rows", rows},  {"cols", cols},
            {"agents", agents}, {"comm_radius", comm_radius}, {"t_min", t_min}};
  }
};

// A sample that does not fit the area it claims (it would draw garbage): why.
struct Unfit : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string bits_text(const std::vector<std::uint64_t>& words, int cells, const char* what) {
  if (words.size() != static_cast<std::size_t>((cells + 63) / 64))
    throw Unfit(std::string(what) + " has " + std::to_string(words.size()) + " words for " + std::to_string(cells) + " cells");
  std::string s(static_cast<std::size_t>(cells), '0');
  for (int c = 0; c < cells; ++c)
    if ((words[static_cast<std::size_t>(c / 64)] >> (c % 64)) & 1u) s[static_cast<std::size_t>(c)] = '1';
  return s;
}

json cells_json(const std::vector<msg::GammaCell>& cells, const Geometry& g, const char* what) {
  if (cells.size() != static_cast<std::size_t>(g.agents))
    throw Unfit(std::string(what) + ": " + std::to_string(cells.size()) + " for " + std::to_string(g.agents) + " agents");
  json out = json::array();
  for (const msg::GammaCell& c : cells) {
    const bool none = c.row() == -1 && c.col() == -1;
    if (!none && (c.row() < 0 || c.row() >= g.rows || c.col() < 0 || c.col() >= g.cols))
      throw Unfit(std::string(what) + ": (" + std::to_string(c.row()) + ", " + std::to_string(c.col()) + ") is outside the " +
                  std::to_string(g.rows) + " x " + std::to_string(g.cols) + " γ grid");
    out.push_back(c.row());
    out.push_back(c.col());
  }
  return out;
}

// One tick as the page draws it, checked against `g`.
json frame_json(const msg::WorldState& w, const Geometry& g) {
  const int n = g.agents;
  const auto& p = w.positions();
  if (p.size() != static_cast<std::size_t>(2 * n))
    throw Unfit("positions: " + std::to_string(p.size()) + " values for " + std::to_string(n) + " agents");
  for (double v : p)
    if (!std::isfinite(v) || std::fabs(v) > 1e7) throw Unfit("positions: a value that is not a position");
  if (!std::isfinite(w.time())) throw Unfit("time is not finite");
  if (w.alive().size() != static_cast<std::size_t>(n)) throw Unfit("alive: not one per agent");
  const auto& links = w.links();
  if (links.size() % 3 != 0) throw Unfit("links: not triples");
  for (std::size_t k = 0; k < links.size(); k += 3)
    if (links[k] < 0 || links[k] >= n || links[k + 1] < 0 || links[k + 1] >= n || links[k + 2] < 0 || links[k + 2] > 2)
      throw Unfit("links: a link of agents or a state that do not exist");
  json alive = json::array();
  for (auto a : w.alive()) alive.push_back(a ? 1 : 0);
  return {{"episode", w.header().episode()},
          {"tick", w.header().tick()},
          {"time", w.time()},
          {"pos", p},
          {"cur", cells_json(w.current(), g, "current")},
          {"next", cells_json(w.next(), g, "next")},
          {"alive", alive},
          {"covered", bits_text(w.covered(), g.rows * g.cols, "covered")},
          {"links", links},
          {"faults",
           {{"lost_exchanges", w.lost_exchanges()},
            {"delayed_exchanges", w.delayed_exchanges()},
            {"lost_positions", w.lost_positions()},
            {"delayed_positions", w.delayed_positions()}}}};
}

const char* mode_name(msg::RunMode m) {
  return m == msg::MODE_LEARNING ? "learning" : m == msg::MODE_GREEDY || m == msg::MODE_GREEDY_BEST ? "trained" : "untrained";
}

// What the page is shown, shared by the source's thread and the server's.
class Board {
 public:
  void set_info(json info) {
    std::lock_guard<std::mutex> l(mu_);
    info_ = std::move(info);
    bump();
  }
  void set_status(const std::string& state, const std::string& text) {
    std::lock_guard<std::mutex> l(mu_);
    if (status_["state"] == state && status_["text"] == text) return;
    status_ = {{"state", state}, {"text", text}};
    bump();
  }
  void add_episode(json e) {
    std::lock_guard<std::mutex> l(mu_);
    episodes_.push_back(std::move(e));
    bump();
  }
  void set_frame(json f) {
    std::lock_guard<std::mutex> l(mu_);
    frame_ = std::move(f);
    ++frame_version_;
    ++frames_;
    bump();
  }
  void refused(const std::string& what) {
    std::lock_guard<std::mutex> l(mu_);
    refused_[what] = refused_.value(what, 0) + 1;
    bump();
  }
  // The samples the viewer's admission refused (inbox.h): JSON {"kind from sender": count}.
  void set_rejected(json r) {
    std::lock_guard<std::mutex> l(mu_);
    if (!r.is_object() || r == rejected_) return;
    rejected_ = std::move(r);
    bump();
  }
  // The whole board, as /api/state gives it.
  json snapshot() const {
    std::lock_guard<std::mutex> l(mu_);
    return {{"info", info_}, {"status", status_}, {"episodes", episodes_}, {"frame", frame_}, {"frames", frames_}, {"refused", refused()}};
  }
  // Server-sent events since `seen` (versions of the board, the episodes, the frame); waits up
  // to `wait` for news. Empty when there is none.
  std::string events(std::uint64_t& seen, std::size_t& episodes_seen, std::uint64_t& frame_seen, double wait) const {
    std::unique_lock<std::mutex> l(mu_);
    cv_.wait_for(l, std::chrono::duration<double>(wait), [&] { return version_ != seen; });
    if (version_ == seen) return "";
    seen = version_;
    std::string out = "event: info\ndata: " + info_.dump() + "\n\nevent: status\ndata: " + status_.dump() +
                      "\n\nevent: refused\ndata: " + refused().dump() + "\n\n";
    for (; episodes_seen < episodes_.size(); ++episodes_seen)
      out += "event: episode\ndata: " + episodes_[episodes_seen].dump() + "\n\n";
    if (frame_version_ != frame_seen && !frame_.is_null()) {
      frame_seen = frame_version_;
      out += "event: frame\ndata: " + frame_.dump() + "\n\n";
    }
    return out;
  }

 private:
  void bump() {
    ++version_;
    cv_.notify_all();
  }
  json refused() const {  // the viewer's own refusals and its admission's
    json r = refused_;
    for (const auto& [k, v] : rejected_.items()) r[k] = v;
    return r;
  }
  mutable std::mutex mu_;
  mutable std::condition_variable cv_;
  std::uint64_t version_ = 1, frame_version_ = 0, frames_ = 0;  // frames_: taken from the fleet
  json info_ = json::object(), status_ = {{"state", "waiting"}, {"text", ""}}, episodes_ = json::array(), frame_;
  json refused_ = json::object(), rejected_ = json::object();
};

// A recording, read whole: per episode its frames (every tick) and its agents' answers.
struct Recorded {
  json info;
  std::vector<std::string> episode_json;  // /api/episode/E
};

Recorded load_recording(const Common& c, const std::string& file) {
  const rec::RecordingSummary first = rec::read_recording(file, [](const rec::RecordedMessage&) { return false; });
  const rec::RunInfo run = info_of(first, file);
  const Scenario s = recorded_scenario(c, run, file);
  const Grid grid(s.area.width, s.area.height, s.sensing_radius);
  Geometry g;
  g.width = grid.width();
  g.height = grid.height();
  g.rows = grid.rows();
  g.cols = grid.cols();
  g.agents = s.agents.count;
  g.comm_radius = s.comm_radius;
  g.t_min = t_min(grid, s.agents.count, s.motion.v_max);
  struct Episode {
    json frames = json::array(), maps = json::array();
    std::string mode = "untrained";
    double T = -1;
    bool covered = false;
  };
  std::map<std::uint32_t, Episode> eps;
  dds::fdds::TypeSupport states_type = dds::topic(dds::TopicId::WorldState).make_type();
  dds::fdds::TypeSupport control_type = dds::topic(dds::TopicId::Control).make_type();
  dds::fdds::TypeSupport report_type = dds::topic(dds::TopicId::Report).make_type();
  dds::fdds::TypeSupport decision_type = dds::topic(dds::TopicId::Decision).make_type();
  msg::WorldStates states;
  msg::EpisodeControl control;
  msg::EpisodeReport report;
  msg::GammaDecision decision;
  long long refused = 0;
  std::string first_refusal;
  const rec::RecordingSummary sum = rec::read_recording(file, [&](const rec::RecordedMessage& m) {
    if (m.encoding != "cdr") return true;
    int index = -1;
    const dds::TopicSpec* t = dds::find_topic(m.topic, g.agents, &index);
    if (!t) return true;
    try {
      if (t->id == dds::TopicId::WorldState) {
        if (!dds::decode(states_type, m.data.data(), m.data.size(), &states)) throw Unfit("not a WorldStates sample");
        for (const msg::WorldState& w : states.states()) eps[w.header().episode()].frames.push_back(frame_json(w, g));
      } else if (t->id == dds::TopicId::Control) {
        if (!dds::decode(control_type, m.data.data(), m.data.size(), &control)) throw Unfit("not an EpisodeControl sample");
        if (control.command() == msg::CONTROL_START) eps[control.header().episode()].mode = mode_name(control.mode());
      } else if (t->id == dds::TopicId::Report) {
        if (!dds::decode(report_type, m.data.data(), m.data.size(), &report)) throw Unfit("not an EpisodeReport sample");
        Episode& e = eps[report.header().episode()];
        e.T = report.T();
        e.covered = report.covered();
      } else if (t->id == dds::TopicId::Decision) {
        if (!dds::decode(decision_type, m.data.data(), m.data.size(), &decision)) throw Unfit("not a GammaDecision sample");
        eps[decision.header().episode()].maps.push_back(
            {{"tick", decision.header().tick()}, {"agent", index},
             {"bits", bits_text(decision.gamma_map(), g.rows * g.cols, "gamma_map")}});
      }
    } catch (const Unfit& e) {
      if (refused++ == 0) first_refusal = m.topic + " at " + std::to_string(m.log_ns) + " ns: " + e.what();
    }
    return true;
  });
  if (refused > 0)
    throw rec::RecordError(file + ": " + std::to_string(refused) + " samples do not fit the recording's scenario (first: " +
                           first_refusal + ")");
  Recorded r;
  json list = json::array();
  for (auto& [k, e] : eps) {
    if (e.frames.empty()) continue;  // an episode whose states were not recorded
    list.push_back({{"episode", k}, {"mode", e.mode}, {"T", e.T < 0 ? json() : json(e.T)}, {"covered", e.covered},
                    {"frames", e.frames.size()}, {"index", r.episode_json.size()}});
    r.episode_json.push_back(json{{"episode", k}, {"mode", e.mode}, {"T", e.T < 0 ? json() : json(e.T)},
                                  {"frames", std::move(e.frames)}, {"maps", std::move(e.maps)}}
                                 .dump());
  }
  if (r.episode_json.empty())
    throw rec::RecordError(file + ": no world states in the recording: nothing to show" +
                           std::string(sum.truncated ? " (it is truncated: " + sum.truncation + ")" : ""));
  r.info = {{"source", "recording"},
            {"file", file},
            {"algo", run.algo},
            {"seed", run.seed},
            {"truncated", sum.truncated},
            {"geometry", g.to_json()},
            {"episodes", list}};
  return r;
}

// The live side: takes the fleet's samples every 20 ms (no wake-up per sample, as the
// recorder) onto the board, until stopped.
void watch_fleet(const Scenario& s, int domain, Board& board) {
  dds::Bus bus(domain, s.network, "observer");
  dds::Admission adm(1000);
  dds::Inbox<dds::TopicId::WorldView> view(bus, -1, adm, dds::Bind::Known, nullptr, false);
  dds::Inbox<dds::TopicId::Control> control(bus, -1, adm, dds::Bind::Known, nullptr, false);
  dds::Inbox<dds::TopicId::Report> report(bus, -1, adm, dds::Bind::Known, nullptr, false);
  dds::Inbox<dds::TopicId::Heartbeat> heartbeat(bus, -1, adm, dds::Bind::Known, nullptr, false);
  Geometry g;
  bool have_geometry = false, over = false;
  std::uint64_t run = 0;
  std::map<std::uint32_t, std::string> modes;
  auto last_word = std::chrono::steady_clock::now();
  bool heard = false;
  board.set_status("waiting", "waiting for a fleet on domain " + std::to_string(domain));
  spdlog::info("view: waiting for a fleet on domain {}", domain);
  auto refuse = [&](const dds::From& from, const std::string& topic, const std::string& why) {
    board.refused(topic + " from " + from.name());
    spdlog::warn("view: refused a sample on {} from {}: {}", topic, from.name(), why);
  };
  for (;;) {
    bus.check_stop();
    // The world's participant is bound from its first frame; once it is gone (its run ended,
    // its process died), the next world's frames start a new run.
    if (adm.bound(dds::Members::world()) && bus.gone(adm.at(dds::Members::world()))) {
      adm.bind(dds::Members::world(), dds::Prefix{});
      adm.set_run(0);
      run = 0;
    }
    board.set_rejected(json::parse(adm.rejected().json(), nullptr, false));
    view.take([&](const msg::WorldView& v, const dds::From& from) {
      try {
        Geometry n;
        n.width = v.width();
        n.height = v.height();
        n.rows = v.rows();
        n.cols = v.cols();
        n.comm_radius = v.comm_radius();
        n.t_min = v.t_min();
        n.agents = static_cast<int>(v.state().alive().size());
        if (!(n.width > 0 && n.height > 0 && n.rows > 0 && n.cols > 0 && n.rows * n.cols <= 65535 && n.agents > 0 &&
              std::isfinite(n.comm_radius) && std::isfinite(n.t_min)))
          throw Unfit("an area, grid or fleet size that cannot be");
        if (v.header().run() != run) {  // a run starts (or the viewer came in during one)
          run = v.header().run();
          adm.bind(dds::Members::world(), from.participant);
          adm.set_run(run);
          g = n;
          have_geometry = true;
          over = false;
          board.set_info({{"source", "live"}, {"domain", domain}, {"run", std::to_string(run)}, {"geometry", g.to_json()}});
        } else if (!(n == g)) {
          throw Unfit("the area changed during the run");
        }
        json f = frame_json(v.state(), g);
        json maps = json::array();
        if (v.maps().size() != static_cast<std::size_t>(g.agents)) throw Unfit("maps: not one per agent");
        for (const msg::GammaMapBits& m : v.maps())
          maps.push_back(m.bits().empty() ? json() : json(bits_text(m.bits(), g.rows * g.cols, "maps")));
        f["maps"] = std::move(maps);
        f["mode"] = mode_name(v.mode());
        f["ended"] = v.ended();
        if (v.ended()) f["T"] = v.T();
        json rejected = json::parse(std::string(v.rejected()), nullptr, false);
        f["rejected"] = rejected.is_object() ? rejected : json::object();
        board.set_frame(std::move(f));
      } catch (const Unfit& e) {
        refuse(from, "uavcov_world_view", e.what());
      }
    });
    control.take([&](const msg::EpisodeControl& m, const dds::From& from) {
      if (m.header().run() != run && run != 0) return;
      (void)from;
      if (m.command() == msg::CONTROL_START) modes[m.header().episode()] = mode_name(m.mode());
      if (m.command() == msg::CONTROL_RUN_OVER) over = true;
    });
    report.take([&](const msg::EpisodeReport& m, const dds::From& from) {
      if (!(std::isfinite(m.T()) && m.T() >= 0)) {
        refuse(from, "uavcov_episode_report", "T is not a time");
        return;
      }
      const auto it = modes.find(m.header().episode());
      board.add_episode({{"episode", m.header().episode()},
                         {"T", m.T()},
                         {"covered", m.covered()},
                         {"mode", it == modes.end() ? "" : it->second}});
    });
    heartbeat.take([&](const msg::Heartbeat&, const dds::From&) {
      last_word = std::chrono::steady_clock::now();
      heard = true;
    });
    const double silent = std::chrono::duration<double>(std::chrono::steady_clock::now() - last_word).count();
    if (over)
      board.set_status("ended", "the fleet's run is over");
    else if (heard && silent > std::max(2.0, s.network.deadline))
      board.set_status("silent", "no word from the fleet for " + std::to_string(static_cast<int>(silent)) + " s");
    else if (have_geometry)
      board.set_status("running", "watching the fleet on domain " + std::to_string(domain));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace

int run_view(const Common& c, const ViewArgs& a) {
  const bool live = a.file.empty();
  if (live && a.domain < 0) throw std::invalid_argument("view: give a recording (FILE.mcap) or --domain D of a live fleet");
  if (!live && a.domain >= 0) throw std::invalid_argument("view: give a recording or --domain, not both");
  Scenario s = c.load();
  if (live && s.network.security_enabled) {
    if (s.network.security.empty())
      throw std::invalid_argument(
          "security is on by default (security.enabled): give --set security.dir=DIR (the fleet's folder: launch logs "
          "it; the viewer joins as 'observer', with read-only grants) or --insecure for a fleet without DDS Security");
    dds::security::check(s.network.security, "observer", a.domain);
  }
  Board board;
  Recorded recorded;
  if (!live) {
    recorded = load_recording(c, a.file);
    board.set_info(recorded.info);
    board.set_status("recording", a.file);
  }
  httplib::Server server;
  // Not cpp-httplib's default SO_REUSEPORT: a second viewer on a port in use would share it
  // silently, each page landing on either.
  server.set_socket_options([](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  server.Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_content(view_assets::kPage, "text/html; charset=utf-8");
  });
  server.Get("/api/state", [&](const httplib::Request&, httplib::Response& res) {
    res.set_content(board.snapshot().dump(), "application/json");
  });
  server.Get(R"(/api/episode/(\d+))", [&](const httplib::Request& req, httplib::Response& res) {
    const std::size_t k = std::stoul(req.matches[1]);
    if (live || k >= recorded.episode_json.size()) {
      res.status = 404;
      res.set_content("{\"error\":\"no such episode\"}", "application/json");
      return;
    }
    res.set_content(recorded.episode_json[k], "application/json");
  });
  std::atomic<bool> closing{false};
  server.Get("/api/events", [&](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-cache");
    auto seen = std::make_shared<std::uint64_t>(0);
    auto eps = std::make_shared<std::size_t>(0);
    auto frame = std::make_shared<std::uint64_t>(0);
    res.set_chunked_content_provider("text/event-stream", [&, seen, eps, frame](std::size_t, httplib::DataSink& sink) {
      if (closing) return false;
      std::string out = board.events(*seen, *eps, *frame, 0.5);
      if (out.empty()) out = ": idle\n\n";  // a comment: finds a page that has gone
      return sink.write(out.data(), out.size());
    });
  });
  int port = a.port;
  if (port == 0) {
    port = server.bind_to_any_port(a.bind);
    if (port < 0) throw std::invalid_argument("view: cannot listen on " + a.bind);
  } else if (!server.bind_to_port(a.bind, port)) {
    throw std::invalid_argument("view: cannot listen on " + a.bind + ":" + std::to_string(port) +
                                " (in use? give another --port, or --port 0 for any free one)");
  }
  const std::string url = "http://" + a.bind + ":" + std::to_string(port) + "/";
  if (c.json)
    std::cout << json{{"url", url}, {"port", port}, {"source", live ? "live" : "recording"}}.dump() << std::endl;
  else
    std::printf("view: %s (%s; Ctrl-C to stop)\n", url.c_str(),
                live ? ("domain " + std::to_string(a.domain)).c_str() : a.file.c_str());
  std::fflush(stdout);
  spdlog::info("view: serving {}", url);
  std::thread http([&] { server.listen_after_bind(); });
  int status = proc::kExitOk;
  try {
    if (live) {
      watch_fleet(s, a.domain, board);
    } else {
      for (;;) {
        if (proc::stop_requested()) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    }
  } catch (const proc::Stopped&) {
  } catch (...) {
    closing = true;
    server.stop();
    http.join();
    throw;
  }
  closing = true;
  server.stop();
  http.join();
  return status;
}

}  // namespace uavcov::cli
