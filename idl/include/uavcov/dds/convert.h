// Core structs <-> IDL samples. Malformed samples (wrong sizes, out-of-grid cells, unknown
// agents) throw DdsError naming the topic, the sender and the field.
#pragma once
#include <uavcov.h>
#include <uavcovPubSubTypes.h>

#include <vector>

#include "uavcov/dds/bus.h"
#include "uavcov/engine.h"
#include "uavcov/training.h"
#include "uavcov/world.h"

namespace uavcov::dds {

// The most learning episodes a run can have (--train-episodes' bound, a resumed run's included).
constexpr std::uint64_t kMaxLearnedEpisodes = 1000000000;

// An episode start (CONTROL_START), checked.
struct EpisodeStart {
  std::uint32_t episode = 0;
  EpisodeMode mode = EpisodeMode::Untrained;
  std::vector<Vec2> starts;
  std::vector<char> alive;       // per agent: takes part in this episode
  bool process_faults = true;    // the world's and coordinator's kills and the stalls apply
  std::uint64_t learned = 0;     // learning episodes of the run before this one
  bool takes_part(int agent) const { return alive[static_cast<std::size_t>(agent)] != 0; }
};
// Throws DdsError naming the field: a mode, start count, position or agent id it cannot be.
EpisodeStart start_of(const msg::EpisodeControl& c, int agents);

// R(T) as an agent learns from it, checked against the scenario.
struct RewardIn {
  double R = 0, T = 0;
  int ticks = 0;
  std::vector<std::vector<int>> final_neighbours;  // per agent
  std::vector<char> learners;                      // per agent: alive at the end, learns
};
RewardIn reward_of(const msg::EpisodicReward& m, const Scenario& s);

// An agent's status: its kind is one of the names.
void check_status(const msg::AgentStatus& st);

// MC-Q's ξ exchange (5.2): a neighbour's question to `self`, checked (its key has the
// learner's `words`, its action is 1..9, its reward a number), and an answer to `self`.
void check_xi_query(const msg::XiQuery& q, int self, int words);
void check_xi_answer(const msg::XiAnswer& a, int self);

msg::RunMode mode_msg(EpisodeMode m);
// The mode of a validated sample's RunMode.
EpisodeMode mode_of(msg::RunMode m);

msg::Stamp stamp(std::uint64_t run, std::uint32_t episode, std::int32_t tick, std::int16_t sender);
msg::GammaCell cell_msg(Cell c);
Cell cell_of(const msg::GammaCell& c, const Grid& g, const char* what);
std::vector<std::uint64_t> words_of(const CellSet& s);
void set_words(CellSet& s, const std::vector<std::uint64_t>& w, const char* what);

void request_msg(const DecisionTask& t, msg::DecisionRequest& out);
// Rebuilds the request agent `self` decides from, checking every field; `maps` holds the
// neighbours' maps and `alive` the alive set (the request's alive points to it; null when the
// world sent none).
DecisionRequest request_of(const msg::DecisionRequest& m, const Grid& g, int agents, int self,
                           std::vector<NeighbourView>& views, std::vector<CellSet>& maps, std::vector<char>& alive);

void decision_msg(const Decision& d, const CellSet& map, int round, msg::GammaDecision& out);
Decision decision_of(const msg::GammaDecision& m, const Grid& g, CellSet& map);

void report_msg(const EpisodeResult& r, const World& w, msg::EpisodeReport& out);
// The world's state at its tick (msg::WorldState), header left to the caller.
void world_state_msg(const World& w, const Grid& g, msg::WorldState& out);
// The ticks of one uavcov_world_state sample (WorldStates).
constexpr std::size_t kStatesPerSample = 512;
// Gathers the world's states tick by tick into samples of up to kStatesPerSample, with the
// requests and answers the world relays: the world process sends one when full, at the
// episode's end and 0.1 s after the last; an in-process recording when full and at the end
// (replay compares the states one by one, wherever samples were cut).
class StateBatch {
 public:
  // `capacity`: the states of a full sample (at most kStatesPerSample).
  explicit StateBatch(std::size_t capacity = kStatesPerSample) : capacity_(capacity) {}
  // Adds the state of `w`'s tick; true when the batch is full (take() it).
  bool add(const World& w, const Grid& g, std::uint64_t run, std::uint32_t episode);
  // A request the world wrote (TopicId::Request) or an answer it took (TopicId::Decision) to or
  // from `agent`, relayed in the batch (uavcov.idl's RelayedSample) as its topic's type serializes it.
  void relay(TopicId topic, int agent, const void* sample, std::uint64_t log_ns, std::uint64_t publish_ns);
  bool empty() const { return n_ == 0 && relayed_ == 0; }
  std::size_t size() const { return n_; }
  // The batch as a sample; clear() starts the next one (in the same storage).
  msg::WorldStates& sample();
  void clear();

 private:
  std::size_t capacity_;
  msg::WorldStates m_;
  std::size_t n_ = 0, relayed_ = 0;  // the states and relayed samples in use of m_'s
  fdds::TypeSupport request_type_, decision_type_;
  eprosima::fastrtps::rtps::SerializedPayload_t payload_;
};
// The relayed samples' topic (Relayed.topic) and back; 0 for a topic that is not relayed.
std::uint8_t relayed_code(TopicId id);
bool relayed_topic(std::uint8_t code, TopicId& id);
// The result and each agent's final neighbours.
EpisodeResult result_of(const msg::EpisodeReport& m, const Scenario& s, const Grid& g, const std::vector<Vec2>& starts,
                        std::vector<std::vector<int>>& final_neighbours);
std::vector<std::int16_t> neighbours_msg(const std::vector<std::vector<int>>& nb);
std::vector<std::vector<int>> neighbours_of(const std::vector<std::int16_t>& flat, int agents, const char* what);

}  // namespace uavcov::dds
