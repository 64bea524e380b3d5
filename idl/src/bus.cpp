#include "uavcov/dds/bus.h"

#include "uavcov/dds/convert.h"
#include "uavcov/dds/security.h"
#include "uavcov/dds/trust.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <map>
#include <mutex>
#include <set>
#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/test_UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <spdlog/spdlog.h>

namespace uavcov::dds {

using eprosima::fastrtps::Duration_t;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;
using RC = eprosima::fastrtps::types::ReturnCode_t;

namespace {
// Seconds as a DDS duration.
Duration_t duration_of(double seconds) {
  const auto s = static_cast<std::int32_t>(seconds);
  return Duration_t(s, static_cast<std::uint32_t>((seconds - s) * 1e9));
}
}  // namespace

// Who was discovered, authenticated or refused, and who left (a process that left before a
// run is forgotten by the coordinator). Fast DDS says nothing of a refused participant.
class Bus::Listener : public fdds::DomainParticipantListener {
 public:
  Listener(bool secured, std::string identity, const DiscoveryView* view)
      : secured_(secured), rank_(rank("uavcov " + identity)), view_(view) {}
  // Of two processes whose handshake hangs, the later in this order starts again:
  // coordinator, world, agent-0, agent-1, ... (-1: not a fleet process).
  static int rank(const std::string& participant) {
    if (participant == "uavcov coordinator") return 0;
    if (participant == "uavcov world") return 1;
    const std::string a = "uavcov agent-";
    if (participant.rfind(a, 0) == 0 && participant.size() > a.size() &&
        participant.find_first_not_of("0123456789", a.size()) == std::string::npos && participant.size() - a.size() < 6)
      return 2 + std::stoi(participant.substr(a.size()));
    return -1;
  }
  void on_participant_discovery(fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using S = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    const Prefix p = to_prefix(info.info.m_guid.guidPrefix);
    const std::string name = info.info.m_participantName.to_string();
    std::lock_guard<std::mutex> l(mu_);
    if (info.status == S::DISCOVERED_PARTICIPANT) {
      seen_[p] = Seen{name, std::chrono::steady_clock::now(), false, false};
      gone_.erase(p);
      spdlog::debug("participant {} ({}) discovered", name, show(p));
    } else if (info.status == S::REMOVED_PARTICIPANT || info.status == S::DROPPED_PARTICIPANT) {
      seen_.erase(p);
      // Kept for take_removed(); a process that never takes them keeps the latest 1024.
      if (removed_.size() >= 1024) removed_.erase(removed_.begin());
      removed_.push_back(p);
      gone_.insert(p);
      spdlog::debug("participant {} ({}) {}", name, show(p), info.status == S::REMOVED_PARTICIPANT ? "left" : "dropped (lease expired)");
    }
  }
  void onParticipantAuthentication(fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    const Prefix p = to_prefix(info.guid.guidPrefix);
    std::lock_guard<std::mutex> l(mu_);
    auto it = seen_.find(p);
    const std::string name = it == seen_.end() ? show(p) : it->second.name + " (" + show(p) + ")";
    if (info.status == eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT) {
      // A discovery view may hide the peer: its handshake looks as if it never completed.
      const bool pretend = view_ && it != seen_.end() && view_->hides(it->second.name);
      if (it != seen_.end() && !pretend) it->second.authenticated = true;
      last_auth_ = std::chrono::steady_clock::now();
      if (pretend) it->second.hung = true;
      spdlog::debug("participant {} authenticated", name);
    } else {
      if (it != seen_.end()) seen_.erase(it);  // refused: not a handshake that hangs
      spdlog::warn("participant {} refused: it did not authenticate with the fleet's CA and permissions", name);
    }
  }
  // A fleet process earlier in the order than this one, discovered more than `seconds` ago
  // (and authenticated, with security): its endpoints should have matched by now.
  bool stuck_peer(const std::string& name, double seconds) const {
    const int r = rank(name);
    if (r < 0 || r >= rank_) return false;
    const auto now = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> l(mu_);
    for (const auto& [p, s] : seen_)
      if (s.name == name && (!secured_ || s.authenticated) && std::chrono::duration<double>(now - s.since).count() > seconds)
        return true;
    return false;
  }
  bool gone(const Prefix& p) const {
    std::lock_guard<std::mutex> l(mu_);
    return gone_.count(p) > 0;
  }
  std::vector<Prefix> take_removed() {
    std::lock_guard<std::mutex> l(mu_);
    std::vector<Prefix> r;
    r.swap(removed_);
    return r;
  }
  std::string unauthenticated(double seconds) const {
    if (!secured_) return {};
    const auto now = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> l(mu_);
    // Handshakes still completing (a large fleet on a busy host): not a hang.
    const bool quiet = std::chrono::duration<double>(now - last_auth_).count() > seconds;
    for (const auto& [p, s] : seen_) {
      if (!quiet && !s.hung) continue;
      const int r = rank(s.name);
      if (!s.authenticated && r >= 0 && r < rank_ && (s.hung || std::chrono::duration<double>(now - s.since).count() > seconds))
        return s.name;
    }
    return {};
  }

 private:
  struct Seen {
    std::string name;
    std::chrono::steady_clock::time_point since;
    bool authenticated = false;
    bool hung = false;  // a discovery view hides its handshake
  };
  bool secured_;
  int rank_;
  const DiscoveryView* view_;
  std::chrono::steady_clock::time_point last_auth_ = std::chrono::steady_clock::now();
  mutable std::mutex mu_;
  std::map<Prefix, Seen> seen_;
  std::vector<Prefix> removed_;
  std::set<Prefix> gone_;
};


int participant_id_of(int sender) {
  const int id = sender == kSenderWorld ? 0 : sender == kSenderCoordinator ? 1 : sender + 2;
  return sender < kSenderCoordinator || id > kMaxParticipantId ? -1 : id;
}

fdds::DomainParticipantQos participant_qos(int domain, const NetworkConfig& net, const std::string& identity,
                                           int participant_id) {
  fdds::DomainParticipantQos pq = fdds::PARTICIPANT_QOS_DEFAULT;
  pq.name("uavcov " + identity);
  // A port Fast DDS finds taken (a process of another run left on this host) it replaces by
  // another (builtin mutation_tries), as it does for an id it picks.
  if (participant_id >= 0) pq.wire_protocol().participant_id = participant_id;
  if (net.security_enabled) {
    // DDS Security (docs/security.md): checked first, since Fast DDS refuses a wrong file
    // without saying which or why.
    const security::Files f = security::check(net.security, identity, domain);
    auto& p = pq.properties().properties();
    p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", "file://" + f.ca);
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", "file://" + f.certificate);
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", "file://" + f.key);
    p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", "file://" + f.ca);
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", "file://" + f.governance);
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", "file://" + f.permissions);
    p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  }
  // The participant lease is how a dead process is noticed (docs/faults.md): network.liveliness,
  // announced four times per lease.
  pq.wire_protocol().builtin.discovery_config.leaseDuration = duration_of(net.liveliness);
  pq.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod = duration_of(net.liveliness / 4);
  pq.transport().use_builtin_transports = false;
  if (net.test_loss > 0) {
    // Fast DDS's test transport: UDPv4 that drops a fraction of the RTPS DATA (and DATA_FRAG)
    // messages; reliable QoS must recover them. Shared memory would bypass it: UDP only.
    auto t = std::make_shared<eprosima::fastdds::rtps::test_UDPv4TransportDescriptor>();
    t->dropDataMessagesPercentage = static_cast<std::uint8_t>(std::lround(net.test_loss * 100));
    t->dropDataFragMessagesPercentage = t->dropDataMessagesPercentage;
    t->maxInitialPeersRange = static_cast<std::uint32_t>(net.max_initial_peers);
    pq.transport().user_transports.push_back(t);
  } else {
    if (net.transport == Transport::ShmUdp)
      pq.transport().user_transports.push_back(std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->maxInitialPeersRange = static_cast<std::uint32_t>(net.max_initial_peers);
    // The system default (212 KiB here) overflows when a hundred participants discover each
    // other through one server (RcvbufErrors by the ten thousand; docs/architecture.md): ask
    // for 4 MiB (the kernel caps it at net.core.rmem_max / wmem_max).
    udp->receiveBufferSize = 4u << 20;
    udp->sendBufferSize = 4u << 20;
    pq.transport().user_transports.push_back(udp);
  }
  std::vector<std::string> peers;
  try {
    peers = parse_peers(net.peers);
  } catch (const ScenarioError& e) {
    throw DdsError(std::string("network.peers: ") + e.what());
  }
  for (const std::string& peer : peers) {
    Locator_t loc;
    IPLocator::setIPv4(loc, peer);
    pq.wire_protocol().builtin.initialPeersList.push_back(loc);
  }
  if (!net.discovery_server.empty()) {
    // "IP:PORT", or "IP:PORT@PREFIX" for a server whose GUID prefix is not the default of
    // server id 0: a secured server's, which DDS Security derives from its certificate and
    // Fast DDS 2.9.1 does not translate (docs/security.md, "A discovery server").
    const std::size_t at = net.discovery_server.find('@');
    const std::string where = net.discovery_server.substr(0, at);
    std::string ip;
    int port = 0;
    if (!parse_host_port(where, ip, port))
      throw DdsError("network.discovery_server: '" + net.discovery_server + "' is not IPv4:PORT or IPv4:PORT@PREFIX");
    if (at == std::string::npos) {
      // Fast DDS 2.9 reads the server list from this variable when the participant is made.
      ::setenv("ROS_DISCOVERY_SERVER", net.discovery_server.c_str(), 1);
    } else {
      eprosima::fastrtps::rtps::RemoteServerAttributes server;
      if (!server.ReadguidPrefix(net.discovery_server.substr(at + 1).c_str()))
        throw DdsError("network.discovery_server: '" + net.discovery_server + "': the prefix is not 12 dotted hex bytes");
      eprosima::fastrtps::rtps::Locator_t loc;
      eprosima::fastrtps::rtps::IPLocator::setIPv4(loc, ip);
      loc.port = static_cast<std::uint32_t>(port);
      server.metatrafficUnicastLocatorList.push_back(loc);
      auto& dc = pq.wire_protocol().builtin.discovery_config;
      dc.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
      dc.m_DiscoveryServers.push_back(server);
    }
  }
  return pq;
}

Bus::Bus(int domain, const NetworkConfig& net, const std::string& identity, int participant_id, const Seams& seams)
    : identity_(identity),
      seams_(seams),
      secured_(net.security_enabled),
      // 0: a NetworkConfig that no scenario resolved (load_scenario does): the smallest default.
      heartbeat_period_(net.heartbeat_period > 0 ? net.heartbeat_period : auto_heartbeat_period(1)) {
  checked_ = party_of(identity, party_, agent_);
  const fdds::DomainParticipantQos pq = participant_qos(domain, net, identity, participant_id);
  listener_ = std::make_unique<Listener>(secured_, identity, seams_.discovery);
  // Discovery callbacks come whatever the mask; none keeps data callbacks with the readers.
  participant_ = fdds::DomainParticipantFactory::get_instance()->create_participant(domain, pq, listener_.get(),
                                                                                  fdds::StatusMask::none());
  if (!participant_)
    throw DdsError("cannot create the DDS participant on domain " + std::to_string(domain) +
                   (participant_id >= 0 ? " with participant id " + std::to_string(participant_id) : std::string()) +
                   (secured_ ? " with the security files of " + identity + " in " + net.security : std::string()));
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) throw DdsError("cannot create the DDS publisher/subscriber");
  waitset_.attach_condition(guard_);
  waitset_.attach_condition(wake_);
  stop_handle_ = proc::add_stop_callback([this] { guard_.set_trigger_value(true); });
}

Bus::~Bus() {
  proc::remove_stop_callback(stop_handle_);
  if (participant_) {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
}

std::string Bus::denied_hint() const {
  return secured_ ? ": the permissions of " + identity_ +
                        " do not grant it (files made for a smaller fleet? uavcov security init DIR --agents N)"
                  : std::string();
}

fdds::Topic* Bus::topic(const std::string& name, fdds::TypeSupport& type) {
  for (auto* t : topics_)
    if (t->get_name() == name) return t;
  if (type.register_type(participant_) != RC::RETCODE_OK) throw DdsError("cannot register type " + type.get_type_name());
  fdds::Topic* t = participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (!t) throw DdsError("cannot create topic " + name);
  topics_.push_back(t);
  return t;
}

void Bus::check_party(const TopicSpec& t, int index, bool write) const {
  if (!checked_) return;
  if (write ? t.writes(party_, agent_, index) : t.reads(party_, agent_, index)) return;
  throw std::logic_error("the topic table does not let " + identity_ + (write ? " write " : " read ") + t.name(index));
}

fdds::DataWriter* Bus::writer(const TopicSpec& t, int index, fdds::TypeSupport type) {
  check_party(t, index, true);
  const std::string name = t.name(index);
  if (type.empty()) type = t.make_type();
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;  // copy the defaults, then set every policy
  q.reliability().kind = t.qos.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = t.qos.keep_last ? fdds::KEEP_LAST_HISTORY_QOS : fdds::KEEP_ALL_HISTORY_QOS;
  q.history().depth = t.qos.depth;
  // Bounded sequences make large maximal samples (a report may carry 5 million visits):
  // memory is taken per sample as it comes, never the maximum times the depth up front.
  q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
  // Data sharing (automatic for bounded types on one host) would map depth x the largest
  // sample of shared memory per writer: off; the shared-memory transport still carries them.
  q.data_sharing().off();
  q.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
  q.reliable_writer_qos().times.heartbeatPeriod = duration_of(heartbeat_period_);
  fdds::DataWriter* w = publisher_->create_datawriter(topic(name, type), q);
  if (!w) throw DdsError("cannot create a writer on " + name + denied_hint());
  return w;
}

fdds::DataReader* Bus::reader(const TopicSpec& t, int index, fdds::DataReaderListener* listener, bool wakes,
                              fdds::TypeSupport type) {
  check_party(t, index, false);
  const std::string name = t.name(index);
  if (type.empty()) type = t.make_type();
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  q.reliability().kind = t.qos.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  // A keyless topic's history is one for all its writers: a flood of another writer's
  // samples can push a bound sender's sample out before it is taken (docs/dds-notes.md 20).
  // KEEP_ALL with resource limits does not help in Fast DDS 2.9.1: the samples it refused
  // were never sent again (measured, docs/security.md). Against that: DDS Security (nobody
  // outside the fleet is matched), and without it the admission's strict mode (inbox.h).
  q.history().kind = t.qos.keep_last ? fdds::KEEP_LAST_HISTORY_QOS : fdds::KEEP_ALL_HISTORY_QOS;
  q.history().depth = t.qos.depth;
  q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
  q.data_sharing().off();
  fdds::DataReader* r = subscriber_->create_datareader(topic(name, type), q, listener,
                                                      listener ? fdds::StatusMask::data_available() : fdds::StatusMask::none());
  if (!r) throw DdsError("cannot create a reader on " + name + denied_hint());
  if (!listener && wakes) {
    r->get_statuscondition().set_enabled_statuses(fdds::StatusMask::data_available());
    waitset_.attach_condition(r->get_statuscondition());
  }
  return r;
}

bool Bus::wait(double seconds) {
  fdds::ConditionSeq active;
  const RC rc = waitset_.wait(active, duration_of(seconds));
  // Reset before the caller looks at anything: a wake() from now on is not lost.
  if (wake_.get_trigger_value()) wake_.set_trigger_value(false);
  return rc == RC::RETCODE_OK;
}

void Bus::wake() { wake_.set_trigger_value(true); }

void Bus::stop() {
  stopped_ = true;
  guard_.set_trigger_value(true);
}

std::vector<Prefix> Bus::take_removed() { return listener_->take_removed(); }
bool Bus::gone(const Prefix& p) const { return listener_->gone(p); }

void Bus::check_start(const MatchList& needed, double seconds) const {
  const std::string who = listener_->unauthenticated(seconds);
  if (!who.empty())
    throw HandshakeStuck("the DDS Security handshake with " + who + " has not completed in " +
                         std::to_string(static_cast<int>(seconds)) + " s (a Fast DDS 2.9.1 race)");
  // Matching still progressing (a large fleet on a busy host) is not a hang: only a list
  // that has not changed for `seconds`.
  if (needed.quiet_for() <= seconds) return;
  std::vector<std::string> peers = needed.missing_peers();
  if (seams_.discovery)
    for (const std::string& peer : needed.peers())
      if (seams_.discovery->hides("uavcov " + peer)) peers.push_back(peer);
  for (const std::string& peer : peers)
    if (listener_->stuck_peer("uavcov " + peer, seconds))
      throw HandshakeStuck("uavcov " + peer + " was discovered " + std::to_string(static_cast<int>(seconds)) +
                           " s ago and its endpoints have still not matched ours (a Fast DDS 2.9.1 discovery race)");
}

bool Bus::stopped() const { return stopped_ || proc::stop_requested(); }

std::array<std::uint8_t, 12> Bus::prefix() const { return to_prefix(participant_->guid().guidPrefix); }

void Bus::check_stop() const {
  if (stopped()) throw proc::Stopped();
  if (check_guard_) check_guard_();
}

WaitWatch::WaitWatch(double deadline_s) : t0_(std::chrono::steady_clock::now()), deadline_(deadline_s) {}

double WaitWatch::elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

bool WaitWatch::expired() const { return elapsed() > deadline_; }

void WaitWatch::note(const std::function<std::string()>& what) {
  if (said_ || elapsed() < 1.0) return;
  said_ = true;
  spdlog::info("waiting {:.1f} s for {}", elapsed(), what());
}

int matched(fdds::DataWriter* w) {
  fdds::PublicationMatchedStatus st;
  w->get_publication_matched_status(st);
  return st.current_count;
}

int matched(fdds::DataReader* r) {
  fdds::SubscriptionMatchedStatus st;
  r->get_subscription_matched_status(st);
  return st.current_count;
}

std::string MatchList::missing() const {
  std::string m;
  for (const auto& w : writers_)
    if (matched(w.e) < w.count)
      m += (m.empty() ? "" : ", ") + w.e->get_topic()->get_name() + " (writer, " + std::to_string(matched(w.e)) + " of " +
           std::to_string(w.count) + " readers matched)";
  for (const auto& r : readers_)
    if (matched(r.e) < r.count)
      m += (m.empty() ? "" : ", ") + r.e->get_topicdescription()->get_name() + " (reader, " + std::to_string(matched(r.e)) +
           " of " + std::to_string(r.count) + " writers matched)";
  return m;
}

std::vector<std::string> MatchList::missing_peers() const {
  std::vector<std::string> p;
  for (const auto& w : writers_)
    if (!w.peer.empty() && matched(w.e) < w.count) p.push_back(w.peer);
  for (const auto& r : readers_)
    if (!r.peer.empty() && matched(r.e) < r.count) p.push_back(r.peer);
  return p;
}

std::vector<std::string> MatchList::peers() const {
  std::vector<std::string> p;
  for (const auto& w : writers_)
    if (!w.peer.empty()) p.push_back(w.peer);
  for (const auto& r : readers_)
    if (!r.peer.empty()) p.push_back(r.peer);
  return p;
}

bool Bus::ready(MatchList& needed) const {
  const bool all = needed.check();
  if (!all || !seams_.discovery) return all;
  for (const std::string& peer : needed.peers())
    if (seams_.discovery->hides("uavcov " + peer)) return false;
  return true;
}

int MatchList::total() const {
  int t = 0;
  for (const auto& w : writers_) t += matched(w.e);
  for (const auto& r : readers_) t += matched(r.e);
  return t;
}

double MatchList::quiet_for() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - changed_).count();
}

bool MatchList::check(double after_s) {
  const int t = total();
  if (t != last_total_) {
    last_total_ = t;
    changed_ = std::chrono::steady_clock::now();
  }
  const std::string m = missing();
  if (m.empty()) return true;
  if (!warned_ && std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count() > after_s) {
    warned_ = true;
    spdlog::warn("still not matched after {:.0f} s: {}", after_s, m);
  }
  return false;
}

bool lock_domain(int d) {
  const std::string path = "/tmp/uavcov-domain-" + std::to_string(d) + ".lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd < 0) return false;
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return true;  // fd stays open: the lock lives with us
  ::close(fd);
  return false;
}

int reserve_domain() {
  const auto start = static_cast<int>((static_cast<std::uint64_t>(::getpid()) * 0x9E3779B97F4A7C15ULL) >> 56);
  for (int k = 0; k < 200; ++k) {
    const int d = 1 + (start + k) % 200;
    const std::string path = "/tmp/uavcov-domain-" + std::to_string(d) + ".lock";
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return d;  // fd stays open: the lock lives with us
    ::close(fd);
  }
  throw DdsError("no free DDS domain id among 1..200 (all locked under /tmp/uavcov-domain-*.lock)");
}

std::uint64_t fresh_run_id() {
  const auto now = std::chrono::system_clock::now().time_since_epoch().count();
  std::uint64_t x = static_cast<std::uint64_t>(now) ^ (static_cast<std::uint64_t>(::getpid()) << 40);
  x = (x ^ (x >> 31)) * 0x9E3779B97F4A7C15ULL;
  return x == 0 ? 1 : x;
}

void clean_shared_memory() {
  if (std::system("fastdds shm clean > /dev/null 2>&1") != 0) {
    // Not fatal: fastdds-tools may be missing; leftover files only matter after a crash.
  }
}

}  // namespace uavcov::dds
