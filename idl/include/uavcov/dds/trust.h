// A fleet that trusts only its own (docs/architecture.md, "One contract per fleet" and
// "Known senders"): the contract every process announces when it joins, the participants
// each role is bound to, and the count of every sample refused.
#pragma once
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <array>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <uavcov.h>

#include "uavcov/decision.h"
#include "uavcov/scenario.h"

namespace uavcov::dds {

constexpr std::uint32_t kProtocolVersion = 11;
// The build: version, commit (when built from a git checkout) and compiler. Bit-identity
// across processes needs one build everywhere, so the contract compares it.
std::string build_id();

using Prefix = std::array<std::uint8_t, 12>;  // a participant's GUID prefix
Prefix prefix_of(const eprosima::fastdds::dds::SampleInfo& info);
// A sample's time (reception or source) in ns since 1970; 0 when unset.
std::uint64_t ns_of(const eprosima::fastrtps::rtps::Time_t& t);
Prefix to_prefix(const eprosima::fastrtps::rtps::GuidPrefix_t& g);
std::string show(const Prefix& p);

// "Who is who" of a run: the participant bound to the world, the coordinator and each
// agent. Index 0 world, 1 coordinator, 2 + i agent i.
class Members {
 public:
  explicit Members(int agents = 0) : p_(static_cast<std::size_t>(agents) + 2) {}
  static int world() { return 0; }
  static int coordinator() { return 1; }
  static int agent(int i) { return 2 + i; }
  bool bound(int slot) const { return p_[static_cast<std::size_t>(slot)] != Prefix{}; }
  const Prefix& at(int slot) const { return p_[static_cast<std::size_t>(slot)]; }
  void bind(int slot, const Prefix& p) { p_[static_cast<std::size_t>(slot)] = p; }
  bool is(int slot, const Prefix& p) const { return bound(slot) && p_[static_cast<std::size_t>(slot)] == p; }
  // The 12 bytes of every slot in order (EpisodeControl.members), and back: throws DdsError
  // on a wrong size.
  std::vector<std::uint8_t> bytes() const;
  void read(const std::vector<std::uint8_t>& b);
  int slots() const { return static_cast<int>(p_.size()); }

 private:
  std::vector<Prefix> p_;
};

// The samples a process refused: counted by kind and sender, logged once per pair (a flood
// of them writes one line). The result of a run carries them (`rejected`). Thread-safe (an
// agent's ξ answers are served on Fast DDS's listener thread).
class Rejections {
 public:
  // `kind`: what the sample was ("decision request"); `sender`: who it came from (the
  // claimed role and the writer's participant); `why`: the first thing wrong with it.
  void add(const std::string& kind, const std::string& sender, const std::string& why);
  // {"<kind> from <sender>": count, ...}, at most `max` bytes of JSON (a summary line last).
  std::string json(std::size_t max = 4096) const;
  long total() const;
  std::map<std::string, long> counts() const;

 private:
  mutable std::mutex mu_;
  std::map<std::string, long> counts_;
  long total_ = 0;
};

// Adds up the rejection summaries of several processes (each a json() string).
void merge_rejections(const std::string& json, std::map<std::string, long>& into);

// A process's contract: what must be equal in every process of a fleet.
struct Contract {
  std::string role;  // "world", "coordinator", "agent 2"
  std::uint32_t protocol = kProtocolVersion;
  std::string build;
  std::string algo;  // "" for the world
  std::uint64_t scenario_hash = 0;
  std::vector<std::string> keys;  // "key=value" of every hashed key and the seed, in table order
};
Contract contract_of(const Scenario& s, const std::string& role, const std::string& algo);
void join_msg(const Contract& c, std::int16_t sender, msg::Join& out);
Contract contract_of(const msg::Join& j);
// Empty if `theirs` may join a fleet whose coordinator holds `mine`; otherwise one line
// naming the first difference: the key and both values, the algorithm, the build or the
// protocol. `who` names the other process ("agent 1 (pid 4242 on host1)").
std::string contract_mismatch(const Contract& mine, const Contract& theirs, const std::string& who);

// The finite-number and range checks every sample goes through (throw DdsError naming the
// field): used by the conversions and the roles.
void check_finite(double v, const char* what);
void check_range(long long v, long long lo, long long hi, const char* what);

}  // namespace uavcov::dds
