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

constexpr std::int16_t kSenderWorld = -1;
constexpr std::int16_t kSenderCoordinator = -2;

msg::RunMode mode_msg(EpisodeMode m);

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
// The result and each agent's final neighbours.
EpisodeResult result_of(const msg::EpisodeReport& m, const Scenario& s, const Grid& g, const std::vector<Vec2>& starts,
                        std::vector<std::vector<int>>& final_neighbours);
std::vector<std::int16_t> neighbours_msg(const std::vector<std::vector<int>>& nb);
std::vector<std::vector<int>> neighbours_of(const std::vector<std::int16_t>& flat, int agents, const char* what);

}  // namespace uavcov::dds
