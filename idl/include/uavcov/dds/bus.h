// One DDS participant per process for its whole life, its topics, and a wait for data.
// QoS (explicit on both sides of every topic, docs/dds-notes.md 1, 2, 8, 9):
//   RELIABLE, VOLATILE, KEEP_LAST 1024, heartbeat network.heartbeat_period (0.05-0.5 s by fleet size), synchronous publishing;
//   participant lease network.liveliness (1 s) announced four times per lease (pitfall 7).
// Transports: shared memory + UDPv4, or UDPv4 only (network.transport); initial peers
// (network.peers, maxInitialPeersRange = network.max_initial_peers) or a discovery server
// (network.discovery_server) instead of multicast.
#pragma once
#include <fastdds/dds/core/condition/GuardCondition.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <array>
#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "uavcov/dds/process.h"
#include "uavcov/dds/seams.h"
#include "uavcov/dds/topics.h"
#include "uavcov/scenario.h"

namespace uavcov::dds {

namespace fdds = eprosima::fastdds::dds;

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A sample that fails its checks (a field out of range, a sender that is not who it must be):
// the inbox that took it refuses and counts it (inbox.h). Thrown by the conversions of
// convert.h and by the roles' own checks of what they take.
class BadSample : public DdsError {
 public:
  using DdsError::DdsError;
};

// How long a start-up may stand still before a process starts again: 4 s for the paper's
// fleet (a handshake takes 10 ms to about 1.3 s here), longer for large fleets on a busy
// host, whose matching stalls for seconds without hanging.
inline double hang_seconds(int agents) { return agents < 6 ? 4.0 : 0.5 * (agents + 2); }
// A start-up that cannot complete on its own (Bus::check_start): a DDS Security handshake or
// the endpoint matching with a participant discovered long ago never finished (Fast DDS
// 2.9.1 races). The process starts again (main.cpp), with a new participant, before any run.
class HandshakeStuck : public DdsError {
 public:
  using DdsError::DdsError;
};

// A process did not answer within network.deadline. `who()` names it ("agent 2", "world").
class PeerSilent : public DdsError {
 public:
  PeerSilent(const std::string& what, std::string who) : DdsError(what), who_(std::move(who)) {}
  const std::string& who() const { return who_; }

 private:
  std::string who_;
};

// Processes that cannot form one fleet: another scenario, build, protocol or algorithm, two
// claiming one role, a domain that already has a run. Bad input: exit 2.
class ContractError : public DdsError {
 public:
  using DdsError::DdsError;
};

// Without DDS Security, a participant outside the run sent it a sample it refused: the run
// cannot vouch for its result and ends (exit 2), naming the intruder (inbox.h, Admission).
class Intrusion : public ContractError {
 public:
  using ContractError::ContractError;
};

// A wait on other processes, against network.deadline: says (at info) once it has lasted a
// second, and whether the deadline has passed.
class WaitWatch {
 public:
  explicit WaitWatch(double deadline_s);
  // Logs "waiting <s> for <what()>" once the wait passes 1 s.
  void note(const std::function<std::string()>& what);
  bool expired() const;
  double elapsed() const;

 private:
  std::chrono::steady_clock::time_point t0_;
  double deadline_;
  bool said_ = false;
};

class MatchList;

// The RTPS participant id of a role (sender: kSenderWorld, kSenderCoordinator or an agent
// id): the world 0, the coordinator 1, agent i i + 2. Its ports follow from it (7400 + 250
// domain + 10 + 2 id, and + 1), so processes that start at the same instant on one host
// never race for them: with ids Fast DDS picks by trying ports, 100 agents started together
// on one host got crossed ports and one of them never discovered anyone
// (docs/architecture.md, "Fleets of more than 10 agents on one host"). Above
// kMaxParticipantId the ports would run into the next domain's: -1 there, Fast DDS picks.
constexpr int kMaxParticipantId = 119;
int participant_id_of(int sender);

// The QoS of a participant of `identity` (transports, discovery, lease, DDS Security's
// properties: the security files checked first, since Fast DDS refuses a wrong one without
// saying which or why). Bus makes its participant with it.
fdds::DomainParticipantQos participant_qos(int domain, const NetworkConfig& net, const std::string& identity,
                                           int participant_id = -1);

class Bus {
 public:
  // `identity`: who this process is ("world", "coordinator", "agent-<i>"; security.h). The
  // participant is named "uavcov <identity>"; with security.enabled it authenticates as it.
  // `participant_id`: its RTPS participant id (participant_id_of), -1: the first free one.
  // `seams`: what a test or tool puts between this process and its transport (seams.h).
  Bus(int domain, const NetworkConfig& net, const std::string& identity, int participant_id = -1, const Seams& seams = {});
  ~Bus();
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  // A writer and a reader of the topic of `index` (an agent id, kSenderWorld for the world's
  // join topic; ignored for single topics), with the table's type and QoS (topics.h). A
  // fleet role (the world, the coordinator, an agent, an observer, the bench's) may make only
  // the endpoints the table gives its role: anything else is a bug (std::logic_error).
  // The reader is served by `listener` on Fast DDS's own thread, or without one wakes wait()
  // when data comes (`wakes`; false: it is only polled, as the heartbeats are).
  // `type` (both): another type support of the topic's type name (raw.h); empty: the table's.
  fdds::DataWriter* writer(const TopicSpec& topic, int index = -1, fdds::TypeSupport type = {});
  fdds::DataReader* reader(const TopicSpec& topic, int index = -1, fdds::DataReaderListener* listener = nullptr,
                           bool wakes = true, fdds::TypeSupport type = {});
  // This participant's identity ("world", "agent-3", ...).
  const std::string& identity() const { return identity_; }
  const Seams& seams() const { return seams_; }
  // All endpoints of `needed` have matched (MatchList::check: after a few seconds of not,
  // one warning), and none is with a peer the seams' discovery view hides.
  bool ready(MatchList& needed) const;
  // Blocks until some reader has data, stop() is called or a stop signal arrives
  // (process.h), or `seconds` pass. False on timeout.
  bool wait(double seconds);
  // Makes the next (or the current) wait() return at once: a listener thread hands work to
  // the thread that waits.
  void wake();
  void stop();
  bool stopped() const;
  // This participant's GUID prefix (who this process is on the bus).
  std::array<std::uint8_t, 12> prefix() const;
  // Throws proc::Stopped once stopped, and whatever the guard throws (an Admission's
  // intrusion): the role's loops call it where they wait.
  void check_stop() const;
  void set_guard(std::function<void()> guard) { check_guard_ = std::move(guard); }
  // The participants that left or were dropped since the last call (the latest 1024).
  std::vector<std::array<std::uint8_t, 12>> take_removed();
  // Whether the participant `p` left or was dropped (its lease, network.liveliness, lapsed:
  // its process died or stopped) and has not been discovered again since. This is how a
  // dead process is noticed (docs/faults.md). Not the DataReader's liveliness status: in
  // Fast DDS 2.9 AUTOMATIC writer liveliness is not participant-aware (eProsima/Fast-DDS
  // #4373, fixed in 2.14 by #4501), and one writer's lapse was seen here to mark every
  // other agent's writer not alive at the same instant.
  bool gone(const std::array<std::uint8_t, 12>& p) const;
  // Before a run: throws HandshakeStuck when a fleet process earlier in the order
  // coordinator, world, agent-0, agent-1, ... was discovered `seconds` ago and has still not
  // authenticated (DDS Security), or an endpoint of `needed` whose peer it is has still not
  // matched. Fast DDS 2.9.1 sometimes never completes either; a new participant does.
  void check_start(const MatchList& needed, double seconds) const;

 private:
  std::function<void()> check_guard_;
  fdds::Topic* topic(const std::string& name, fdds::TypeSupport& type);
  std::string denied_hint() const;
  // The table's party of this identity, and the agent id of an agent; checked_ false for an
  // identity of no role (tests, tools), whose endpoints the table does not restrict.
  void check_party(const TopicSpec& t, int index, bool write) const;
  std::string identity_;
  Seams seams_;
  Party party_ = Party::Observer;
  int agent_ = -1;
  bool checked_ = false;
  bool secured_ = false;
  double heartbeat_period_ = 0.05;  // network.heartbeat_period
  class Listener;
  std::unique_ptr<Listener> listener_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::vector<fdds::Topic*> topics_;
  fdds::WaitSet waitset_;
  fdds::GuardCondition guard_;
  fdds::GuardCondition wake_;
  std::atomic<bool> stopped_{false};
  int stop_handle_ = 0;
};

// Takes every available sample of a reader into `f` (valid data only).
template <typename T>
int drain(fdds::DataReader* r, const std::function<void(const T&)>& f) {
  T sample;
  fdds::SampleInfo info;
  int n = 0;
  while (r->take_next_sample(&sample, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data) continue;
    f(sample);
    ++n;
  }
  return n;
}

// Takes every available sample with its SampleInfo (valid data only).
template <typename T>
int drain_info(fdds::DataReader* r, const std::function<void(const T&, const fdds::SampleInfo&)>& f) {
  T sample;
  fdds::SampleInfo info;
  int n = 0;
  while (r->take_next_sample(&sample, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data) continue;
    f(sample, info);
    ++n;
  }
  return n;
}

// Writes one sample; a write Fast DDS refuses (write() false) throws DdsError naming the
// topic, never a sample silently not sent.
template <typename T>
void send(fdds::DataWriter* w, T& sample) {
  if (!w->write(&sample)) throw DdsError("Fast DDS refused to write a sample on " + w->get_topic()->get_name());
}

// Matched remote endpoints.
int matched(fdds::DataWriter* w);
int matched(fdds::DataReader* r);

// The endpoints a process needs matched before it is ready, and which are not yet: a start-up
// that hangs names the topics it waits for (logged once after a few seconds).
class MatchList {
 public:
  // `peer`: the identity of the one process at the other end ("coordinator", "world",
  // "agent-3"; "" for several), for Bus::check_start.
  void need(fdds::DataWriter* w, int count = 1, const std::string& peer = "") { writers_.push_back({w, count, peer}); }
  void need(fdds::DataReader* r, int count = 1, const std::string& peer = "") { readers_.push_back({r, count, peer}); }
  // A writer observers read too (network.observers): `base` readers of the fleet and then
  // `observers` more.
  void need_observed(fdds::DataWriter* w, int base, int observers) {
    if (observers > 0) writers_.push_back({w, base + observers, "observer"});
  }
  // The peers of the endpoints not matched yet.
  std::vector<std::string> missing_peers() const;
  // The peers of every endpoint.
  std::vector<std::string> peers() const;
  // Seconds since the number of matches last changed (as of the last check()).
  double quiet_for() const;
  // "uavcov_x (writer, 0 of 1 matched), ..."; empty when all are.
  std::string missing() const;
  // all(), and after `after_s` seconds of not all, one warning naming what is missing.
  bool check(double after_s = 5.0);

 private:
  template <typename E>
  struct Need {
    E* e;
    int count;
    std::string peer;
  };
  std::vector<Need<fdds::DataWriter>> writers_;
  std::vector<Need<fdds::DataReader>> readers_;
  int total() const;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point changed_ = t0_;
  int last_total_ = -1;
  bool warned_ = false;
};

// A DDS domain id no other uavcov run on this host holds: the first of 1..200, starting
// from a hash of the pid, whose lock file /tmp/uavcov-domain-<D>.lock this process can
// lock. The lock is held until the process exits (children inherit nothing: O_CLOEXEC).
int reserve_domain();
// Takes the lock of domain `d` (launch --domain D): false if another uavcov run holds it.
bool lock_domain(int d);

// A fresh run id from the clock and pid (the only place a run id comes from wall time).
std::uint64_t fresh_run_id();
// Removes leftover Fast DDS shared-memory files ("fastdds shm clean").
void clean_shared_memory();

}  // namespace uavcov::dds
