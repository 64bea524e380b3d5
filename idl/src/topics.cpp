#include "uavcov/dds/topics.h"

#include <algorithm>

namespace uavcov::dds {
namespace {
template <TopicId Id>
fdds::TypeSupport make() {
  return fdds::TypeSupport(new typename TopicType<Id>::PubSub());
}
using P = Party;
}  // namespace

const std::vector<TopicSpec>& topic_table() {
  static const std::vector<TopicSpec> table = {
      {TopicId::Control, "uavcov_episode_control", Naming::Single, "uavcov::msg::EpisodeControl", "episode control",
       {P::Coordinator}, {P::World, P::Agents, P::Observer}, true, {}, &make<TopicId::Control>,
       "the start of each episode (mode, start positions, who takes part, the members table, the run's learning "
       "episodes), a checkpoint request, the end of the run"},
      {TopicId::Request, "uavcov_decision_request", Naming::PerAgent, "uavcov::msg::DecisionRequest", "decision request",
       {P::World}, {P::Indexed}, true, {}, &make<TopicId::Request>,
       "a tick at which the agent must decide, with only what the link filter lets it hear: its neighbours within "
       "r_c, their current and next γ points and γ-maps, its own position, the coverage counts; or its scripted kill "
       "(observers get each one inside uavcov_world_state)"},
      {TopicId::Decision, "uavcov_gamma_decision", Naming::PerAgent, "uavcov::msg::GammaDecision", "γ decision",
       {P::Indexed}, {P::World}, true, {}, &make<TopicId::Decision>,
       "the answer to a request: action, next γ point, case, A', the agent's γ-map after fusion (observers get "
       "each one the world takes inside uavcov_world_state)"},
      {TopicId::Report, "uavcov_episode_report", Naming::Single, "uavcov::msg::EpisodeReport", "episode report",
       {P::World}, {P::Coordinator, P::Observer}, true, {}, &make<TopicId::Report>,
       "the episode is over: T, covered, hash, visits, final neighbours, counters, losses, the world's wall profile"},
      {TopicId::Reward, "uavcov_episodic_reward", Naming::Single, "uavcov::msg::EpisodicReward", "episodic reward",
       {P::Coordinator}, {P::Agents, P::Observer}, true, {}, &make<TopicId::Reward>,
       "R(T) (4.7) with each agent's final neighbours and who learns: the learning trigger"},
      {TopicId::Status, "uavcov_agent_status", Naming::PerAgent, "uavcov::msg::AgentStatus", "agent status",
       {P::Indexed}, {P::Coordinator, P::Observer}, true, {}, &make<TopicId::Status>,
       "learned (after each reward, with the Q-table checksum and the samples refused) or saved (a checkpoint)"},
      {TopicId::Join, "uavcov_join", Naming::PerRole, "uavcov::msg::Join", "join",
       {P::Indexed}, {P::Coordinator, P::Observer}, true, {}, &make<TopicId::Join>,
       "every 200 ms until the process first flies: its contract, pid, host, and whether its writers have matched"},
      {TopicId::Heartbeat, "uavcov_heartbeat", Naming::Single, "uavcov::msg::Heartbeat", "heartbeat",
       // Best effort: a heartbeat is news of the moment; a lost one is replaced 0.25 s later,
       // and resending it, with its acknowledgements, would be traffic for nothing.
       {P::World, P::Coordinator}, {P::World, P::Coordinator, P::Agents, P::Observer}, true, {false, true, 64},
       &make<TopicId::Heartbeat>, "every 0.25 s from the main loops of the world and the coordinator"},
      {TopicId::XiQuery, "uavcov_xi_query", Naming::PerAgent, "uavcov::msg::XiQuery", "ξ query",
       {P::OtherAgents}, {P::Indexed, P::Observer}, true, {}, &make<TopicId::XiQuery>,
       "MC-Q's (5.2): an agent asks the agent the topic names for its ξ(s, a)"},
      {TopicId::XiAnswer, "uavcov_xi_answer", Naming::PerAgent, "uavcov::msg::XiAnswer", "ξ answer",
       {P::OtherAgents}, {P::Indexed, P::Observer}, true, {}, &make<TopicId::XiAnswer>,
       "a neighbour's ξ answer to the agent the topic names, which asked"},
      {TopicId::WorldState, "uavcov_world_state", Naming::Single, "uavcov::msg::WorldStates", "world state",
       {P::World}, {P::Observer}, true, {}, &make<TopicId::WorldState>,
       "while an observer has matched it, every tick in samples of up to 64 (at least every 0.1 s): positions, velocities, γ points, who is "
       "alive, the global coverage, the r_c links with the link filter's verdict, the fault counters; and, relayed, "
       "every decision request the world wrote and every answer it took since the last sample"},
      {TopicId::WorldView, "uavcov_world_view", Naming::Single, "uavcov::msg::WorldView", "world view",
       // Best effort, the last one: a viewer shows the moment, and one that falls behind
       // drops frames rather than holding the world's writer up.
       {P::World}, {P::Observer}, true, {false, true, 1}, &make<TopicId::WorldView>,
       "while a viewer (uavcov view) has matched it, at most 20 times a second and at each episode's end: the "
       "tick of the moment (as in uavcov_world_state), each agent's own γ-map, the area, r_c, T_min, and T at an "
       "episode's end; not recorded"},
      {TopicId::BenchPing, "uavcov_bench_ping", Naming::Single, "uavcov::msg::AgentStatus", "bench ping",
       {P::BenchPing}, {P::BenchPong}, false, {}, &make<TopicId::BenchPing>, "bench --dds: the round trip's ping"},
      {TopicId::BenchPong, "uavcov_bench_pong", Naming::Single, "uavcov::msg::AgentStatus", "bench pong",
       {P::BenchPong}, {P::BenchPing}, false, {}, &make<TopicId::BenchPong>, "bench --dds: the round trip's pong"},
      {TopicId::BareRequest, "uavcov_bench_ping", Naming::PerAgent, "uavcov::msg::DecisionRequest", "bare request",
       {P::BenchPing}, {P::BenchPong}, false, {}, &make<TopicId::BareRequest>,
       "bench --dds's bare fleet: a request of the fleet's size to the pong the topic names"},
      {TopicId::BareAnswer, "uavcov_bench_pong", Naming::PerAgent, "uavcov::msg::GammaDecision", "bare answer",
       {P::BenchPong}, {P::BenchPing}, false, {}, &make<TopicId::BareAnswer>,
       "bench --dds's bare fleet: the answer of the pong the topic names"},
  };
  return table;
}

bool party_of(const std::string& identity, Party& party, int& agent) {
  agent = -1;
  if (identity == "world") {
    party = Party::World;
  } else if (identity == "coordinator") {
    party = Party::Coordinator;
  } else if (identity == "bench-ping") {
    party = Party::BenchPing;
  } else if (identity == "bench-pong") {
    party = Party::BenchPong;
  } else if (identity == "observer") {
    party = Party::Observer;
  } else if (identity.rfind("agent-", 0) == 0 && identity.size() > 6 && identity.size() < 12 &&
             identity.find_first_not_of("0123456789", 6) == std::string::npos) {
    party = Party::Agents;
    agent = std::stoi(identity.substr(6));
  } else {
    return false;
  }
  return true;
}

const TopicSpec& topic(TopicId id) { return topic_table()[static_cast<std::size_t>(id)]; }

std::string TopicSpec::name(int index) const {
  switch (naming) {
    case Naming::Single: return base;
    case Naming::PerAgent: return std::string(base) + "_" + std::to_string(index);
    case Naming::PerRole: return index == kSenderWorld ? std::string(base) + "_world" : std::string(base) + "_" + std::to_string(index);
  }
  return base;
}

namespace {
// Whether `party` (an agent: `agent`) is among `parties` for the topic of `index`.
bool among(const std::vector<Party>& parties, Party party, int agent, int index) {
  for (Party p : parties) {
    if (p == party && p != Party::Agents) return true;
    if (party != Party::Agents) continue;  // the remaining cases are about an agent
    if (p == Party::Agents || (p == Party::Indexed && agent == index) || (p == Party::OtherAgents && agent != index)) return true;
  }
  // The world's join topic: the world is the role its index names.
  return party == Party::World && index == kSenderWorld &&
         std::find(parties.begin(), parties.end(), Party::Indexed) != parties.end();
}
}  // namespace

bool TopicSpec::writes(Party party, int agent, int index) const { return among(writers, party, agent, index); }
bool TopicSpec::reads(Party party, int agent, int index) const { return among(readers, party, agent, index); }

bool TopicSpec::may_claim(int sender, int index) const {
  if (sender == kSenderWorld) return writes(Party::World, -1, index);
  if (sender == kSenderCoordinator) return writes(Party::Coordinator, -1, index);
  return sender >= 0 && writes(Party::Agents, sender, index);
}

std::vector<int> TopicSpec::indices(int agents) const {
  std::vector<int> out;
  if (naming == Naming::Single) return {-1};
  if (naming == Naming::PerRole) out.push_back(kSenderWorld);
  for (int i = 0; i < agents; ++i) out.push_back(i);
  return out;
}

const TopicSpec* find_topic(const std::string& name, int agents, int* index) {
  for (const TopicSpec& t : topic_table())
    for (int i : t.indices(agents))
      if (t.name(i) == name) {
        if (index) *index = i;
        return &t;
      }
  return nullptr;
}

}  // namespace uavcov::dds
