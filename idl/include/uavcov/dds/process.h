// What every uavcov process shares outside the core: logging (spdlog), stopping on a
// signal, and following its launcher into death.
//
// Stopping follows Fast DDS's own examples: a signal (SIGINT, SIGTERM, SIGHUP) sets a stop
// flag and wakes every waiting Bus through its guard condition; the role's loop sees the
// flag, returns, and the Bus deletes its entities, so nothing is left in /dev/shm.
#pragma once
#include <atomic>
#include <functional>
#include <stdexcept>
#include <string>

namespace uavcov::proc {

// Exit statuses of every uavcov process.
constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;    // a run failed at run time
constexpr int kExitBadInput = 2;  // usage, scenario, files
constexpr int kExitSilent = 3;    // another process went silent past network.deadline

struct LogOptions {
  std::string level = "info";  // trace, debug, info, warn, error, off ("" for the caller's default)
  std::string file;            // also write every line at `level` here; stderr gets warnings and errors
};
// Names the process in every line: "[time] [level] [<name> pid <pid>] message". Throws
// std::invalid_argument for an unknown level and std::runtime_error for a file it cannot open.
void init_logging(const std::string& name, const LogOptions& o);
// The level names, for the command line's check.
bool valid_log_level(const std::string& level);
// Writes an error line into the log file only (the caller printed it on stderr already).
void log_error_to_file(const std::string& msg);

// A process's exit record: one small JSON file that says how it ended, which its launcher
// reads instead of its log (docs/architecture.md, "Faults, deadlines and stopping"):
//   {"role": "agent", "id": 2, "pid": 4242, "status": 3, "cause": "silent", "silent": "world",
//    "message": "...", "episode": 63, "tick": 211}
// cause: ok, bad-input, failed, silent (then "silent" names who), stopped (a signal, then
// "signal"), scripted-kill (faults.processes: the process ended itself). Without a path set
// nothing is written.
void set_exit_record(const std::string& path, const std::string& role, int id);
// Where the process is in its run, for the record: the episode and tick it works on (-1: none).
void note_place(long episode, long tick);
// Writes the record, atomically, once (later calls do nothing).
void write_exit_record(int status, const std::string& cause, const std::string& message, const std::string& silent = "",
                       int signal = 0);

// Thrown by a role's loop once a stop was requested; main turns it into 128 + signal.
class Stopped : public std::exception {
 public:
  const char* what() const noexcept override { return "stopped by a signal"; }
};

// Blocks SIGINT, SIGTERM and SIGHUP in the calling thread (and so in every thread it starts
// later, Fast DDS's among them) and waits for them on a thread of its own. Make one, first
// thing, in a process that must stop cleanly; at most one at a time.
class SignalStop {
 public:
  SignalStop();
  ~SignalStop();
  SignalStop(const SignalStop&) = delete;
  SignalStop& operator=(const SignalStop&) = delete;
};
// The signal that asked this process to stop (0: none).
int stop_signal();
bool stop_requested();
// Asks for a stop as a signal would (tests, internal failures).
void request_stop(int sig);
// Called once when a stop is requested (from the signal thread); returns a handle for
// remove_stop_callback. A callback registered after the stop runs at once.
int add_stop_callback(std::function<void()> f);
void remove_stop_callback(int handle);

// In a child process after fork(): SIGTERM when the parent dies (PR_SET_PDEATHSIG), and an
// immediate exit if it already has. `parent` is the pid before the fork.
void die_with_parent(int parent);

// The CPU time this host has been busy since boot, all cores, in seconds (/proc/stat: all
// but idle, iowait and steal; 10 ms resolution); -1 where it cannot be read. For wall-time figures
// (uavcov bench --dds), never for a result.
double host_busy_seconds();

}  // namespace uavcov::proc
