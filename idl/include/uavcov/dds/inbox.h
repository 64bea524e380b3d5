// The one admission path of the fleet (docs/architecture.md, "Known senders"), and typed
// writers, both made from the topic table (topics.h).
//
// A sample reaches a role only through an Inbox, which admits it in this order:
//   1. the sender it claims (Stamp.sender) is one the table lets write this topic: agent i on
//      agent i's decision topic, the world on the report topic, ...;
//   2. its writer's participant is the one the run bound to that sender (the members table
//      of each episode start; the coordinator binds them from the joins);
//   3. it belongs to this run (Stamp.run);
//   4. the role takes it: the role's own expectations (the episode, tick or round it waits
//      for) make it stale, or the conversion of its fields into the core's value (convert.h)
//      refuses it with a DdsError.
// A sample that fails 1, 2 or the conversion (BadSample) is refused and counted by kind and sender
// (Rejections; logged once per pair); one of another run or a stale one is dropped without a
// word (a restarted or late process's leftovers are normal). Before a process knows its run
// (the world and the agents until the first start that binds them), samples pass 2 and 3
// marked unbound: the role's start-up rules decide (RunFollower, the agent's early requests).
//
// Without DDS Security (Admission::set_strict) a refusal of a sample from a participant that
// was never a member of this process's run is an intrusion: the process ends at its next
// check (Bus::check_stop) with Intrusion, naming the participant, the topic and the claim,
// since a run that someone outside it could write to cannot vouch for its result. With
// security nobody outside the fleet is matched at all (docs/security.md).
#pragma once
#include <atomic>
#include <mutex>
#include <set>
#include <string>

#include "uavcov/dds/bus.h"
#include "uavcov/dds/topics.h"
#include "uavcov/dds/trust.h"

namespace uavcov::dds {

// Who sent an admitted sample.
struct From {
  Prefix participant{};
  std::int16_t sender = 0;  // Stamp.sender, a sender the topic admits
  bool bound = false;       // the participant is the one bound to `sender` (false: before the run)
  std::uint64_t received_ns = 0, sourced_ns = 0;  // its reception and source times (ns since 1970)
  // "sender 2 (participant 0f...)": how refusals name it.
  std::string name() const { return "sender " + std::to_string(sender) + " (participant " + show(participant) + ")"; }
};

// Who is who in this process's run, and its run id, shared by every inbox of the process
// (thread-safe: an agent's inboxes are served on Fast DDS's listener threads too), and the
// samples it refused.
class Admission {
 public:
  explicit Admission(int agents) : agents_(agents), members_(agents) {}
  int agents() const { return agents_; }
  // The run and its members: the world and the agents learn them from an episode start, the
  // coordinator makes them. Until set_run, no sender is bound.
  void set_run(std::uint64_t run) { run_.store(run); }
  std::uint64_t run() const { return run_.load(); }
  void set_members(const Members& m) {
    std::lock_guard<std::mutex> l(mu_);
    members_ = m;
    for (int slot = 0; slot < agents_ + 2; ++slot)
      if (m.bound(slot)) known_.insert(m.at(slot));
  }
  void bind(int slot, const Prefix& p) {
    std::lock_guard<std::mutex> l(mu_);
    members_.bind(slot, p);
    if (p != Prefix{}) known_.insert(p);
  }
  // Whether `p` is or was a member of this run (a restarted agent's old participant was).
  bool known(const Prefix& p) const {
    std::lock_guard<std::mutex> l(mu_);
    return known_.count(p) > 0;
  }
  // Without DDS Security: a refusal of a sample from a participant outside the run is an
  // intrusion (above).
  // `heartbeats`: a refused heartbeat is one too (the world's and the agents': a second
  // coordinator beating on their run's domain); the coordinator's own check of a busy domain
  // reads the others' heartbeats, and counts them only.
  void set_strict(bool strict, bool heartbeats = true) {
    strict_ = strict;
    strict_heartbeats_ = heartbeats;
  }
  bool strict() const { return strict_; }
  bool strict_heartbeats() const { return strict_heartbeats_; }
  // Refuses a sample: counted by kind and sender; an intrusion when strict and its
  // participant was never a member (`topic`: the topic's name, for the message).
  void refuse(const std::string& kind, const std::string& topic, const From& from, const std::string& sender,
              const std::string& why) {
    rejected_.add(kind, sender, why);
    if (!strict_) return;
    std::lock_guard<std::mutex> l(mu_);
    if (!intrusion_.empty() || known_.count(from.participant) > 0) return;
    const std::string role = from.sender == kSenderWorld         ? std::string("the world")
                             : from.sender == kSenderCoordinator ? std::string("the coordinator")
                                                                 : "agent " + std::to_string(from.sender);
    // A claim of no role at all (a forged sender id) has no slot.
    const bool role_exists = from.sender >= kSenderCoordinator && from.sender < agents_;
    const bool bound = role_exists && members_.bound(slot_of(from.sender));
    intrusion_ = "participant " + show(from.participant) + ", not a member of this run, sent a sample (" + kind +
                 ") claiming " + role + " on " + topic + " (refused: " + why + ")" +
                 (bound ? "; participant " + show(members_.at(slot_of(from.sender))) + " is " + role + " in this run"
                        : std::string()) +
                 "; without DDS Security (security.enabled: false) anyone on the domain can write to the fleet, and a "
                 "run written to cannot vouch for its result";
    intruded_ = true;
  }
  // Throws Intrusion once one was seen (the role's loops, through Bus::check_stop).
  void check() const {
    if (!intruded_) return;  // every loop of a role calls it: no lock until there is news
    std::lock_guard<std::mutex> l(mu_);
    if (!intrusion_.empty()) throw Intrusion(intrusion_);
  }
  Members members() const {
    std::lock_guard<std::mutex> l(mu_);
    return members_;
  }
  bool bound(int slot) const {
    std::lock_guard<std::mutex> l(mu_);
    return members_.bound(slot);
  }
  bool is(int slot, const Prefix& p) const {
    std::lock_guard<std::mutex> l(mu_);
    return members_.is(slot, p);
  }
  Prefix at(int slot) const {
    std::lock_guard<std::mutex> l(mu_);
    return members_.at(slot);
  }
  Rejections& rejected() { return rejected_; }
  const Rejections& rejected() const { return rejected_; }

  // The members slot of a sender (kSenderWorld, kSenderCoordinator, an agent id).
  static int slot_of(int sender) {
    return sender == kSenderWorld ? Members::world() : sender == kSenderCoordinator ? Members::coordinator() : Members::agent(sender);
  }

 private:
  int agents_;
  std::atomic<std::uint64_t> run_{0};
  mutable std::mutex mu_;
  Members members_;
  std::set<Prefix> known_;
  std::atomic<bool> strict_{false}, strict_heartbeats_{true};
  std::string intrusion_;  // the first
  std::atomic<bool> intruded_{false};
  Rejections rejected_;
};

// How an inbox checks the participant of a sample (step 2).
enum class Bind : std::uint8_t {
  Known,  // only the participant bound to the claimed sender (unbound ones pass, marked, before the run)
  Role,   // no participant and no run check: the role binds participants itself (the coordinator's joins)
};

// A typed writer of a topic of the table.
template <TopicId Id>
class Writer {
 public:
  using Msg = typename TopicType<Id>::Msg;
  Writer() = default;
  Writer(Bus& bus, int index = -1) : w_(bus.writer(topic(Id), index)), index_(index), filter_(bus.seams().send) {}
  // Writes one sample; throws DdsError naming the topic when Fast DDS refuses it. A send
  // filter of the seams (seams.h) may lose it on the way instead.
  void send(Msg& m) const {
    if (filter_ && !filter_->pass(topic(Id), index_, m.header())) return;
    dds::send(w_, m);
  }
  // The same without throwing (Fast DDS's listener threads): false when refused.
  bool try_send(Msg& m) const noexcept {
    if (filter_ && !filter_->pass(topic(Id), index_, m.header())) return true;
    return w_->write(&m);
  }
  // The send filter's verdict on `m` (seams.h), asked on the caller's thread; send_passed()
  // then writes it, on any thread (the world's states: world_node.cpp's StateSender).
  bool passes(const Msg& m) const { return !filter_ || filter_->pass(topic(Id), index_, m.header()); }
  void send_passed(Msg& m) const { dds::send(w_, m); }
  int matched() const { return dds::matched(w_); }
  fdds::DataWriter* get() const { return w_; }
  explicit operator bool() const { return w_ != nullptr; }

 private:
  fdds::DataWriter* w_ = nullptr;
  int index_ = -1;
  SendFilter* filter_ = nullptr;
};

// A typed reader of a topic of the table, and the admission of its samples (above).
template <TopicId Id>
class Inbox {
 public:
  using Msg = typename TopicType<Id>::Msg;
  Inbox() = default;
  // `listener`: served on Fast DDS's thread; null: the Bus's wait() wakes for it, or (not
  // `wakes`) it is only polled.
  Inbox(Bus& bus, int index, Admission& admission, Bind bind = Bind::Known, fdds::DataReaderListener* listener = nullptr,
        bool wakes = true)
      : spec_(&topic(Id)), index_(index), admission_(&admission), bind_(bind),
        r_(bus.reader(*spec_, index, listener, wakes)) {}

  // Takes every sample now available: `take(m, from)` gets each admitted one. A BadSample it
  // throws refuses the sample (counted, with its message as the reason); it returns
  // normally for a sample it uses or finds stale; anything else it throws goes on to the
  // caller. Returns how many samples were admitted.
  template <class F>
  int take(F&& take) {
    Msg m;
    fdds::SampleInfo info;
    int n = 0;
    while (r_->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      From from;
      if (!admit(m.header(), info, from)) continue;
      try {
        take(static_cast<const Msg&>(m), static_cast<const From&>(from));
        ++n;
      } catch (const BadSample& e) {
        refuse(from, e.what());
      }
    }
    return n;
  }
  // Refuses a sample the role took and then found wrong (a request kept before the run from
  // a participant that turned out not to be the world).
  void refuse(const From& from, const std::string& why) { refuse(from, from.name(), why); }
  // The same, the sender named as `sender` ("agent 1 (pid 42 on h, participant ...)").
  void refuse(const From& from, const std::string& sender, const std::string& why) {
    if (spec_->id == TopicId::Heartbeat && !admission_->strict_heartbeats()) {  // the coordinator's: counted only
      admission_->rejected().add(spec_->kind, sender, why);
      return;
    }
    admission_->refuse(spec_->kind, spec_->name(index_), from, sender, why);
  }
  fdds::DataReader* get() const { return r_; }
  int matched() const { return dds::matched(r_); }
  const TopicSpec& spec() const { return *spec_; }

 private:
  // Steps 1-3.
  bool admit(const msg::Stamp& h, const fdds::SampleInfo& info, From& from) {
    from.participant = prefix_of(info);
    from.sender = h.sender();
    from.received_ns = ns_of(info.reception_timestamp);
    from.sourced_ns = ns_of(info.source_timestamp);
    if (!spec_->may_claim(h.sender(), index_)) {
      refuse(from, "claims a sender that may not write " + spec_->name(index_));
      return false;
    }
    if (bind_ == Bind::Role) return true;
    if (h.sender() >= admission_->agents()) {
      refuse(from, "agent " + std::to_string(h.sender()) + " does not exist");
      return false;
    }
    const int slot = Admission::slot_of(h.sender());
    if (admission_->bound(slot)) {
      if (!admission_->is(slot, from.participant)) {
        refuse(from, "not the participant of " + role_name(h.sender()) + " in this run");
        return false;
      }
      from.bound = true;
    }
    const std::uint64_t run = admission_->run();
    if (run == 0 || h.run() == run) return true;
    // Another run's: dropped; without security, from a participant outside this run, an
    // intrusion (a flood of them could push this run's samples out of the history).
    if (admission_->strict() && (spec_->id != TopicId::Heartbeat || admission_->strict_heartbeats()) &&
        !admission_->known(from.participant))
      refuse(from, "of another run");
    return false;
  }
  static std::string role_name(int sender) {
    return sender == kSenderWorld ? "the world" : sender == kSenderCoordinator ? "the coordinator" : "agent " + std::to_string(sender);
  }

  const TopicSpec* spec_ = nullptr;
  int index_ = -1;
  Admission* admission_ = nullptr;
  Bind bind_ = Bind::Known;
  fdds::DataReader* r_ = nullptr;
};

}  // namespace uavcov::dds
