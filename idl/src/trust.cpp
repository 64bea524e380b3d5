#include "uavcov/dds/trust.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "uavcov/dds/bus.h"

#include "uavcov_build_id.h"  // UAVCOV_BUILD_ID, written at every build (idl/build_id.cmake)

namespace uavcov::dds {

std::string build_id() { return UAVCOV_BUILD_ID; }

Prefix to_prefix(const eprosima::fastrtps::rtps::GuidPrefix_t& g) {
  Prefix p{};
  for (std::size_t k = 0; k < p.size(); ++k) p[k] = g.value[k];
  return p;
}

Prefix prefix_of(const eprosima::fastdds::dds::SampleInfo& info) { return to_prefix(info.sample_identity.writer_guid().guidPrefix); }

std::uint64_t ns_of(const eprosima::fastrtps::rtps::Time_t& t) {
  if (t.seconds() < 0) return 0;
  return static_cast<std::uint64_t>(t.seconds()) * 1000000000ULL + t.nanosec();
}

std::string show(const Prefix& p) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%02x%02x%02x%02x.%02x%02x%02x%02x.%02x%02x%02x%02x", p[0], p[1], p[2], p[3], p[4], p[5],
                p[6], p[7], p[8], p[9], p[10], p[11]);
  return buf;
}

std::vector<std::uint8_t> Members::bytes() const {
  std::vector<std::uint8_t> b;
  for (const Prefix& p : p_) b.insert(b.end(), p.begin(), p.end());
  return b;
}

void Members::read(const std::vector<std::uint8_t>& b) {
  if (b.size() != p_.size() * 12)
    throw BadSample("members table of " + std::to_string(b.size()) + " bytes, expected " + std::to_string(p_.size() * 12));
  for (std::size_t s = 0; s < p_.size(); ++s)
    for (std::size_t k = 0; k < 12; ++k) p_[s][k] = b[s * 12 + k];
}

long Rejections::total() const {
  std::lock_guard<std::mutex> l(mu_);
  return total_;
}

std::map<std::string, long> Rejections::counts() const {
  std::lock_guard<std::mutex> l(mu_);
  return counts_;
}

void Rejections::add(const std::string& kind, const std::string& sender, const std::string& why) {
  const std::string key = kind + " from " + sender;
  std::lock_guard<std::mutex> l(mu_);
  ++total_;
  if (counts_[key]++ == 0) spdlog::warn("refused: {} from {}: {} (more of these are counted, not logged)", kind, sender, why);
}

std::string Rejections::json(std::size_t max) const {
  std::lock_guard<std::mutex> l(mu_);
  nlohmann::json j = nlohmann::json::object();
  long rest = 0;
  for (const auto& [k, n] : counts_) {
    nlohmann::json t = j;
    t[k] = n;
    if (t.dump().size() + 64 > max) {
      rest += n;
      continue;
    }
    j = std::move(t);
  }
  if (rest > 0) j["(others)"] = rest;
  return j.dump();
}

void merge_rejections(const std::string& json, std::map<std::string, long>& into) {
  if (json.empty()) return;
  const auto j = nlohmann::json::parse(json, nullptr, false);
  if (!j.is_object()) return;
  for (const auto& [k, v] : j.items())
    if (v.is_number_integer()) into[k] += v.get<long>();
}

Contract contract_of(const Scenario& s, const std::string& role, const std::string& algo) {
  Contract c;
  c.role = role;
  c.build = build_id();
  c.algo = algo;
  c.scenario_hash = scenario_hash(s);
  c.keys = contract_values(s);
  return c;
}

void join_msg(const Contract& c, std::int16_t sender, msg::Join& out) {
  msg::Stamp st;
  st.run(0);
  st.episode(0);
  st.tick(-1);
  st.sender(sender);
  out.header(st);
  out.protocol(c.protocol);
  out.build(c.build.substr(0, 96));
  out.algo(c.algo);
  out.scenario_hash(c.scenario_hash);
  std::vector<eprosima::fastrtps::fixed_string<320>> keys;
  for (const auto& k : c.keys) keys.emplace_back(k.substr(0, 320));
  out.keys(keys);
}

Contract contract_of(const msg::Join& j) {
  Contract c;
  c.protocol = j.protocol();
  c.build = j.build();
  c.algo = j.algo();
  c.scenario_hash = j.scenario_hash();
  for (const auto& k : j.keys()) c.keys.push_back(k.to_string());
  return c;
}

std::string contract_mismatch(const Contract& mine, const Contract& theirs, const std::string& who) {
  if (theirs.protocol != mine.protocol)
    return who + " speaks protocol " + std::to_string(theirs.protocol) + ", this coordinator " + std::to_string(mine.protocol);
  if (theirs.build != mine.build) return who + " is another build (" + theirs.build + "; this one: " + mine.build + ")";
  if (!theirs.algo.empty() && theirs.algo != mine.algo)
    return who + " runs --algo " + theirs.algo + ", the coordinator --algo " + mine.algo;
  auto key_of = [](const std::string& kv) { return kv.substr(0, kv.find('=')); };
  auto value_of = [](const std::string& kv) { return kv.substr(kv.find('=') == std::string::npos ? kv.size() : kv.find('=') + 1); };
  std::map<std::string, std::string> there;
  for (const auto& kv : theirs.keys) there[key_of(kv)] = value_of(kv);
  for (const auto& kv : mine.keys) {
    const auto it = there.find(key_of(kv));
    if (it == there.end()) return who + " does not know key " + key_of(kv);
    if (it->second != value_of(kv))
      return who + " runs another scenario: key " + key_of(kv) + " = " + it->second + " there, " + value_of(kv) + " here";
  }
  if (theirs.keys.size() != mine.keys.size()) return who + " has " + std::to_string(theirs.keys.size()) + " contract keys, this coordinator " + std::to_string(mine.keys.size());
  if (theirs.scenario_hash != mine.scenario_hash) return who + " has another scenario hash";
  return "";
}

void check_finite(double v, const char* what) {
  if (!std::isfinite(v)) throw BadSample(std::string(what) + " is not a finite number");
}

void check_range(long long v, long long lo, long long hi, const char* what) {
  if (v < lo || v > hi)
    throw BadSample(std::string(what) + " = " + std::to_string(v) + " outside " + std::to_string(lo) + ".." + std::to_string(hi));
}

}  // namespace uavcov::dds
