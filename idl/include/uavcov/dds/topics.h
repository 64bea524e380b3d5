// The fleet's topics: one table (docs/architecture.md, "Topics"). Every writer and reader of
// every process is made from it (Bus::writer, Bus::reader), each with the table's type and
// QoS; DDS Security's permissions are written from it (security.cpp), and so is who may claim
// to have sent a sample (inbox.h); an observer (a recorder, a viewer) finds every topic here.
#pragma once
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include <uavcov.h>
#include <uavcovPubSubTypes.h>

namespace uavcov::dds {

namespace fdds = eprosima::fastdds::dds;

// Stamp.sender of the world and of the coordinator; agents are 0..N-1.
constexpr std::int16_t kSenderWorld = -1;
constexpr std::int16_t kSenderCoordinator = -2;

// Who takes part in a topic, given the topic's index (an agent id, or kSenderWorld for the
// join topic of the world).
enum class Party : std::uint8_t {
  World,
  Coordinator,
  Indexed,      // the role the index names: agent <index> (the world for the world's join topic)
  OtherAgents,  // every agent but agent <index>
  Agents,       // every agent
  Observer,     // a passive participant that only reads (a recorder, a viewer)
  BenchPing,    // `uavcov bench --dds`'s asking side
  BenchPong,    // and its answering side
};

// How a topic's name follows from its index.
enum class Naming : std::uint8_t {
  Single,    // the base name
  PerAgent,  // base + "_<agent>"
  PerRole,   // base + "_world" for kSenderWorld, base + "_<agent>" for an agent
};

struct TopicQos {
  bool reliable = true;  // RELIABLE, else BEST_EFFORT
  bool keep_last = true;
  int depth = 1024;      // KEEP_LAST depth
};

enum class TopicId : std::uint8_t {
  Control,
  Request,
  Decision,
  Report,
  Reward,
  Status,
  Join,
  Heartbeat,
  XiQuery,
  XiAnswer,
  WorldState,   // the world's state per tick, for observers
  WorldView,    // the tick of the moment, for live viewers
  BenchPing,    // the round trip's ping
  BenchPong,    // and pong
  BareRequest,  // the bench's bare fleet: the fleet's request and answer types
  BareAnswer,
};

struct TopicSpec {
  TopicId id;
  const char* base;
  Naming naming;
  const char* type;        // the IDL type (module::Struct), as DDS names it
  const char* kind;        // what a refused sample is called in the counts ("γ decision")
  std::vector<Party> writers;
  std::vector<Party> readers;
  bool fleet;              // a topic of a fleet's run (false: the bench's own)
  TopicQos qos;
  fdds::TypeSupport (*make_type)();
  const char* doc;         // what it carries and when

  // The topic's name for `index` (an agent id, kSenderWorld; ignored for Single).
  std::string name(int index = 0) const;
  // Whether a participant of `party` (an agent: `agent`) may write / read the topic of `index`.
  bool writes(Party party, int agent, int index) const;
  bool reads(Party party, int agent, int index) const;
  // Whether a sample on the topic of `index` may claim Stamp.sender `sender`.
  bool may_claim(int sender, int index) const;
  // Every index this topic has in a fleet of `agents` (one, -1, for Single; each agent for
  // PerAgent; the world and each agent for PerRole).
  std::vector<int> indices(int agents) const;
};

// The party of a participant's identity ("world", "coordinator", "agent-<i>", "observer",
// "bench-ping", "bench-pong"; security.h names them), and an agent's id; false for an
// identity of no role (a test's participant, a tool's), which the table does not restrict.
bool party_of(const std::string& identity, Party& party, int& agent);

// The whole table, in a fixed order.
const std::vector<TopicSpec>& topic_table();
const TopicSpec& topic(TopicId id);
// The spec and index whose name is `name` in a fleet of `agents`; null when none is.
const TopicSpec* find_topic(const std::string& name, int agents, int* index = nullptr);

// The generated type of each topic, for the typed writers and inboxes (inbox.h).
template <TopicId Id>
struct TopicType;
#define UAVCOV_TOPIC_TYPE(ID, MSG)            \
  template <>                                 \
  struct TopicType<TopicId::ID> {             \
    using Msg = msg::MSG;                     \
    using PubSub = msg::MSG##PubSubType;      \
  };
UAVCOV_TOPIC_TYPE(Control, EpisodeControl)
UAVCOV_TOPIC_TYPE(Request, DecisionRequest)
UAVCOV_TOPIC_TYPE(Decision, GammaDecision)
UAVCOV_TOPIC_TYPE(Report, EpisodeReport)
UAVCOV_TOPIC_TYPE(Reward, EpisodicReward)
UAVCOV_TOPIC_TYPE(Status, AgentStatus)
UAVCOV_TOPIC_TYPE(Join, Join)
UAVCOV_TOPIC_TYPE(Heartbeat, Heartbeat)
UAVCOV_TOPIC_TYPE(XiQuery, XiQuery)
UAVCOV_TOPIC_TYPE(XiAnswer, XiAnswer)
UAVCOV_TOPIC_TYPE(WorldState, WorldStates)
UAVCOV_TOPIC_TYPE(WorldView, WorldView)
UAVCOV_TOPIC_TYPE(BenchPing, AgentStatus)
UAVCOV_TOPIC_TYPE(BenchPong, AgentStatus)
UAVCOV_TOPIC_TYPE(BareRequest, DecisionRequest)
UAVCOV_TOPIC_TYPE(BareAnswer, GammaDecision)
#undef UAVCOV_TOPIC_TYPE

}  // namespace uavcov::dds
