#include "uavcov/dds/process.h"

#include <pthread.h>
#include <signal.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "uavcov/fileio.h"

namespace uavcov::proc {
namespace {
std::atomic<int> g_signal{0};
std::mutex g_mu;
std::map<int, std::function<void()>> g_callbacks;
int g_next = 1;
std::atomic<bool> g_watching{false};

void fire(int sig) {
  int expected = 0;
  if (!g_signal.compare_exchange_strong(expected, sig)) return;  // only the first one counts
  std::map<int, std::function<void()>> cbs;
  {
    std::lock_guard<std::mutex> lock(g_mu);
    cbs = g_callbacks;
  }
  for (auto& [h, f] : cbs) f();
}

sigset_t stop_set() {
  sigset_t s;
  sigemptyset(&s);
  sigaddset(&s, SIGINT);
  sigaddset(&s, SIGTERM);
  sigaddset(&s, SIGHUP);
  return s;
}

std::thread g_thread;
std::shared_ptr<spdlog::sinks::basic_file_sink_mt> g_file;
}  // namespace

namespace {
struct Record {
  std::mutex mu;
  std::string path, role;
  int id = -1;
  std::atomic<long> episode{-1}, tick{-1};
  bool written = false;
};
Record& record() {
  static Record r;
  return r;
}
}  // namespace

void set_exit_record(const std::string& path, const std::string& role, int id) {
  Record& r = record();
  std::lock_guard<std::mutex> l(r.mu);
  r.path = path;
  r.role = role;
  r.id = id;
}

void note_place(long episode, long tick) {
  record().episode.store(episode, std::memory_order_relaxed);
  record().tick.store(tick, std::memory_order_relaxed);
}

void write_exit_record(int status, const std::string& cause, const std::string& message, const std::string& silent,
                       int signal) {
  Record& r = record();
  std::lock_guard<std::mutex> l(r.mu);
  if (r.path.empty() || r.written) return;
  r.written = true;
  nlohmann::json j = {{"role", r.role},   {"pid", ::getpid()},   {"status", status}, {"cause", cause},
                      {"message", message}, {"episode", r.episode.load()}, {"tick", r.tick.load()}};
  if (r.id >= 0) j["id"] = r.id;
  if (!silent.empty()) j["silent"] = silent;
  if (signal > 0) j["signal"] = signal;
  try {
    write_file_atomic(r.path, j.dump() + "\n");
  } catch (const std::exception& e) {
    spdlog::error("cannot write the exit record {}: {}", r.path, e.what());
  }
}

void log_error_to_file(const std::string& msg) {
  if (!g_file) return;
  spdlog::details::log_msg m(spdlog::default_logger()->name(), spdlog::level::err, msg);
  g_file->log(m);
  g_file->flush();
}

bool valid_log_level(const std::string& level) {
  return level == "trace" || level == "debug" || level == "info" || level == "warn" || level == "error" ||
         level == "off";
}

void init_logging(const std::string& name, const LogOptions& o) {
  if (!valid_log_level(o.level)) throw std::invalid_argument("--log-level: unknown level '" + o.level + "'");
  const auto level = spdlog::level::from_str(o.level);
  std::vector<spdlog::sink_ptr> sinks;
  auto err = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  if (!o.file.empty()) {
    std::shared_ptr<spdlog::sinks::basic_file_sink_mt> file;
    try {
      file = std::make_shared<spdlog::sinks::basic_file_sink_mt>(o.file, false);
    } catch (const spdlog::spdlog_ex& e) {
      throw std::runtime_error("--log-file " + o.file + ": cannot open: " + e.what());
    }
    file->set_level(level);
    file->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%l] [%n pid %P] %v");
    sinks.push_back(file);
    g_file = file;
    err->set_level(std::max(level, spdlog::level::warn));
  } else {
    err->set_level(level);
  }
  sinks.push_back(err);
  auto logger = std::make_shared<spdlog::logger>(name, sinks.begin(), sinks.end());
  logger->set_level(level);
  logger->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%l] [%n pid %P] %v");
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
}

SignalStop::SignalStop() {
  if (g_watching.exchange(true)) throw std::logic_error("SignalStop: one at a time");
  const sigset_t s = stop_set();
  pthread_sigmask(SIG_BLOCK, &s, nullptr);
  g_thread = std::thread([] {
    const sigset_t set = stop_set();
    const timespec tick{0, 100'000'000};
    while (g_watching) {
      const int sig = sigtimedwait(&set, nullptr, &tick);
      if (sig > 0) fire(sig);
    }
  });
}

SignalStop::~SignalStop() {
  g_watching = false;
  if (g_thread.joinable()) g_thread.join();
}

int stop_signal() { return g_signal.load(); }
bool stop_requested() { return g_signal.load() != 0; }
void request_stop(int sig) { fire(sig); }

int add_stop_callback(std::function<void()> f) {
  int h;
  {
    std::lock_guard<std::mutex> lock(g_mu);
    h = g_next++;
    g_callbacks[h] = f;
  }
  if (stop_requested()) f();
  return h;
}

void remove_stop_callback(int handle) {
  std::lock_guard<std::mutex> lock(g_mu);
  g_callbacks.erase(handle);
}

void die_with_parent(int parent) {
  ::prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (::getppid() != parent) ::_exit(kExitFailed);  // it died before the prctl
}

double host_busy_seconds() {
  std::FILE* f = std::fopen("/proc/stat", "r");
  if (!f) return -1;
  unsigned long long v[8] = {};
  const int n = std::fscanf(f, "cpu %llu %llu %llu %llu %llu %llu %llu %llu", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5],
                            &v[6], &v[7]);
  std::fclose(f);
  if (n < 5) return -1;
  unsigned long long busy = 0;  // user nice system [idle iowait] irq softirq [steal]; guest is in user
  for (int k = 0; k < std::min(n, 7); ++k)
    if (k != 3 && k != 4) busy += v[k];
  return static_cast<double>(busy) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

}  // namespace uavcov::proc
