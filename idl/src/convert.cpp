#include "uavcov/dds/convert.h"

#include <cmath>
#include <string>

#include "uavcov/dds/trust.h"

#include "uavcov/reward.h"

namespace uavcov::dds {

msg::Stamp stamp(std::uint64_t run, std::uint32_t episode, std::int32_t tick, std::int16_t sender) {
  msg::Stamp s;
  s.run(run);
  s.episode(episode);
  s.tick(tick);
  s.sender(sender);
  return s;
}

msg::RunMode mode_msg(EpisodeMode m) {
  switch (m) {
    case EpisodeMode::Untrained: return msg::MODE_UNTRAINED;
    case EpisodeMode::Learning: return msg::MODE_LEARNING;
    case EpisodeMode::Greedy: return msg::MODE_GREEDY;
    case EpisodeMode::GreedyBest: return msg::MODE_GREEDY_BEST;
  }
  return msg::MODE_UNTRAINED;
}

EpisodeMode mode_of(msg::RunMode m) {
  return m == msg::MODE_LEARNING      ? EpisodeMode::Learning
         : m == msg::MODE_GREEDY      ? EpisodeMode::Greedy
         : m == msg::MODE_GREEDY_BEST ? EpisodeMode::GreedyBest
                                      : EpisodeMode::Untrained;
}

msg::GammaCell cell_msg(Cell c) {
  msg::GammaCell m;
  m.row(static_cast<std::int16_t>(c.row));
  m.col(static_cast<std::int16_t>(c.col));
  return m;
}

Cell cell_of(const msg::GammaCell& m, const Grid& g, const char* what) {
  const Cell c{m.row(), m.col()};
  if (!g.contains(c))
    throw BadSample(std::string(what) + ": cell (" + std::to_string(c.row) + ", " + std::to_string(c.col) +
                   ") outside the " + std::to_string(g.rows()) + " x " + std::to_string(g.cols()) + " map");
  return c;
}

std::vector<std::uint64_t> words_of(const CellSet& s) {
  return s.words();
}

void set_words(CellSet& s, const std::vector<std::uint64_t>& w, const char* what) {
  if (w.size() != s.words().size())
    throw BadSample(std::string(what) + ": γ-map of " + std::to_string(w.size()) + " words, expected " +
                   std::to_string(s.words().size()));
  for (std::size_t i = 0; i < w.size(); ++i) s.words()[i] = w[i];
  const int extra = static_cast<int>(w.size() * 64) - s.size();
  if (extra > 0 && (s.words().back() >> (64 - extra)) != 0)
    throw BadSample(std::string(what) + ": γ-map has bits beyond its " + std::to_string(s.size()) + " cells");
}

void request_msg(const DecisionTask& t, msg::DecisionRequest& out) {
  const DecisionRequest& r = t.request;
  out.agent(static_cast<std::int16_t>(t.agent));
  out.round(static_cast<std::int16_t>(r.round));
  out.reason(r.reason == DecisionReason::Reached ? msg::REASON_REACHED : msg::REASON_CONFLICT);
  out.x(r.position.x());
  out.y(r.position.y());
  std::array<std::int32_t, 10> cov{};
  for (std::size_t a = 0; a < 10; ++a) cov[a] = r.coverings[a];
  out.coverings(cov);
  out.arrival_coverings(r.arrival_coverings);
  std::vector<std::uint64_t> alive;  // empty: everyone
  if (r.alive != nullptr) {
    alive.assign((r.alive->size() + 63) / 64, 0);
    for (std::size_t j = 0; j < r.alive->size(); ++j)
      if ((*r.alive)[j]) alive[j >> 6] |= std::uint64_t{1} << (j & 63);
  }
  out.alive(std::move(alive));
  std::vector<msg::NeighbourInfo> nb;
  for (int j = 0; j < r.neighbour_count; ++j) {
    msg::NeighbourInfo n;
    n.id(static_cast<std::int16_t>(r.neighbours[j].id));
    n.current(cell_msg(r.neighbours[j].current));
    n.next(cell_msg(r.neighbours[j].next));
    n.gamma_map(words_of(*r.neighbours[j].map));
    nb.push_back(std::move(n));
  }
  out.neighbours(std::move(nb));
}

DecisionRequest request_of(const msg::DecisionRequest& m, const Grid& g, int agents, int self,
                           std::vector<NeighbourView>& views, std::vector<CellSet>& maps, std::vector<char>& alive) {
  const char* what = "decision request";
  if (m.reason() != msg::REASON_REACHED && m.reason() != msg::REASON_CONFLICT)  // REASON_KILLED is handled by the agent
    throw BadSample("decision request: reason " + std::to_string(static_cast<std::uint32_t>(m.reason())));
  if (m.agent() != self) throw BadSample("decision request: addressed to agent " + std::to_string(m.agent()));
  check_range(m.header().tick(), 0, kMaxEpisodeTicks, "decision request: tick");
  check_range(m.round(), 0, agents + 1, "decision request: round");
  check_finite(m.x(), "decision request: x");
  check_finite(m.y(), "decision request: y");
  if (m.x() < -g.width() || m.x() > 2 * g.width() || m.y() < -g.height() || m.y() > 2 * g.height())
    throw BadSample("decision request: position far outside the area");
  for (std::size_t a = 1; a < 10; ++a) check_range(m.coverings()[a], -1, 1LL << 30, "decision request: coverings");
  check_range(m.arrival_coverings(), -1, 1LL << 30, "decision request: arrival_coverings");
  const auto& bits = m.alive();
  if (!bits.empty()) {
    const std::size_t words = (static_cast<std::size_t>(agents) + 63) / 64;
    if (bits.size() != words)
      throw BadSample("decision request: alive set of " + std::to_string(bits.size()) + " words, expected " +
                     std::to_string(words));
    const int extra = static_cast<int>(words * 64) - agents;
    if (extra > 0 && (bits.back() >> (64 - extra)) != 0)
      throw BadSample("decision request: alive set names agents beyond the " + std::to_string(agents));
    alive.assign(static_cast<std::size_t>(agents), 0);
    for (int j = 0; j < agents; ++j) alive[static_cast<std::size_t>(j)] = static_cast<char>((bits[static_cast<std::size_t>(j) >> 6] >> (j & 63)) & 1U);
    if (!alive[static_cast<std::size_t>(self)]) throw BadSample("decision request: the alive set does not hold its addressee");
  }
  const auto& nb = m.neighbours();
  if (static_cast<int>(nb.size()) >= agents) throw BadSample("decision request: " + std::to_string(nb.size()) + " neighbours");
  maps.resize(nb.size(), CellSet(g.cells()));
  views.resize(nb.size());
  std::vector<char> seen(static_cast<std::size_t>(agents), 0);
  for (std::size_t j = 0; j < nb.size(); ++j) {
    if (nb[j].id() < 0 || nb[j].id() >= agents || nb[j].id() == self || seen[static_cast<std::size_t>(nb[j].id())])
      throw BadSample("decision request: neighbour id " + std::to_string(nb[j].id()));
    seen[static_cast<std::size_t>(nb[j].id())] = 1;
    set_words(maps[j], nb[j].gamma_map(), what);
    views[j] = NeighbourView{nb[j].id(), cell_of(nb[j].current(), g, what), cell_of(nb[j].next(), g, what), &maps[j]};
  }
  DecisionRequest r;
  r.tick = m.header().tick();
  r.round = m.round();
  r.reason = m.reason() == msg::REASON_REACHED ? DecisionReason::Reached : DecisionReason::Conflict;
  r.position = Vec2(m.x(), m.y());
  for (std::size_t a = 0; a < 10; ++a) r.coverings[a] = m.coverings()[a];
  r.arrival_coverings = m.arrival_coverings();
  r.neighbours = views.data();
  r.neighbour_count = static_cast<int>(views.size());
  r.alive = bits.empty() ? nullptr : &alive;
  return r;
}

void decision_msg(const Decision& d, const CellSet& map, int round, msg::GammaDecision& out) {
  out.round(static_cast<std::int16_t>(round));
  out.action(static_cast<std::uint8_t>(d.action));
  out.target(cell_msg(d.target));
  out.decision_case(d.kase == DecisionCase::Restricted ? msg::CASE_RESTRICTED
                    : d.kase == DecisionCase::Nearest  ? msg::CASE_NEAREST
                    : d.kase == DecisionCase::Planned  ? msg::CASE_PLANNED
                                                       : msg::CASE_HOVER);
  out.restricted(d.restricted.bits());
  out.gamma_map().assign(map.words().begin(), map.words().end());  // into the sample's own storage
}

Decision decision_of(const msg::GammaDecision& m, const Grid& g, CellSet& map) {
  const std::string what = "γ decision of agent " + std::to_string(m.header().sender());
  Decision d;
  if (m.action() < 1 || m.action() > 9) throw BadSample(what + ": action " + std::to_string(m.action()));
  const auto kase = static_cast<std::uint32_t>(m.decision_case());
  if (kase > static_cast<std::uint32_t>(msg::CASE_PLANNED)) throw BadSample(what + ": case " + std::to_string(kase));
  if ((m.restricted() & ~0x3FEu) != 0) throw BadSample(what + ": restricted set beyond actions 1..9");
  d.action = m.action();
  d.target = cell_of(m.target(), g, what.c_str());
  d.kase = m.decision_case() == msg::CASE_RESTRICTED ? DecisionCase::Restricted
           : m.decision_case() == msg::CASE_NEAREST  ? DecisionCase::Nearest
           : m.decision_case() == msg::CASE_PLANNED  ? DecisionCase::Planned
                                                     : DecisionCase::Hover;
  d.restricted = ActionSet(m.restricted());
  set_words(map, m.gamma_map(), what.c_str());
  return d;
}

std::vector<std::int16_t> neighbours_msg(const std::vector<std::vector<int>>& nb) {
  std::vector<std::int16_t> flat;
  for (const auto& l : nb) {
    flat.push_back(static_cast<std::int16_t>(l.size()));
    for (int j : l) flat.push_back(static_cast<std::int16_t>(j));
  }
  return flat;
}

std::vector<std::vector<int>> neighbours_of(const std::vector<std::int16_t>& flat, int agents, const char* what) {
  std::vector<std::vector<int>> out(static_cast<std::size_t>(agents));
  std::size_t k = 0;
  for (int i = 0; i < agents; ++i) {
    if (k >= flat.size()) throw BadSample(std::string(what) + ": final neighbours list too short");
    const int n = flat[k++];
    if (n < 0 || n >= agents || k + static_cast<std::size_t>(n) > flat.size())
      throw BadSample(std::string(what) + ": bad final neighbours list");
    for (int m = 0; m < n; ++m) {
      const int j = flat[k++];
      if (j < 0 || j >= agents) throw BadSample(std::string(what) + ": neighbour id " + std::to_string(j));
      out[static_cast<std::size_t>(i)].push_back(j);
    }
  }
  if (k != flat.size()) throw BadSample(std::string(what) + ": final neighbours list too long");
  return out;
}

void report_msg(const EpisodeResult& r, const World& w, msg::EpisodeReport& out) {
  out.T(r.T);
  out.covered(r.covered);
  out.ticks(r.ticks);
  out.trajectory_hash(r.hash);
  out.min_separation(r.min_separation);
  out.min_separation_tick(r.min_separation_tick);
  out.near_miss_ticks(r.near_miss_ticks);
  out.decisions(r.decisions);
  out.conflicts(r.conflicts);
  out.unresolved_conflicts(r.unresolved_conflicts);
  out.diagonal_moves(r.diagonal_moves);
  out.rounds(r.rounds);
  std::vector<std::vector<int>> nb;
  for (int i = 0; i < w.agents(); ++i) nb.push_back(w.neighbours(i));
  out.final_neighbours(neighbours_msg(nb));
  std::vector<std::int32_t> visits;
  for (std::size_t i = 0; i < r.agents.size(); ++i)
    for (const Visit& v : r.agents[i].visits) {
      visits.insert(visits.end(), {static_cast<std::int32_t>(i), v.cell.row, v.cell.col, v.tick, v.earlier_coverings});
    }
  out.visits(std::move(visits));
  std::vector<std::int32_t> lost;
  for (const LostAgent& l : r.lost_agents) lost.insert(lost.end(), {l.agent, l.tick, static_cast<std::int32_t>(l.cause)});
  out.lost_agents(std::move(lost));
  out.lost_exchanges(static_cast<std::int32_t>(r.lost_exchanges));
  out.delayed_exchanges(static_cast<std::int32_t>(r.delayed_exchanges));
  out.lost_positions(static_cast<std::int32_t>(r.lost_positions));
  out.delayed_positions(static_cast<std::int32_t>(r.delayed_positions));
}

// Into `out`'s own sequences, which keep their storage from one tick to the next (a batch
// reuses its states): the world builds this every tick while an observer listens.
void world_state_msg(const World& w, const Grid& g, msg::WorldState& out) {
  // Every tick of an observed run comes here (the world's states, a viewer's frames), so each
  // sequence is sized once and filled in place: element by element (push_back) and a Cell
  // per covered bit (Grid::cell's division) were most of its time at N = 10.
  const int n = w.agents();
  const auto un = static_cast<std::size_t>(n);
  out.time(w.time());
  auto& p = out.positions();
  auto& v = out.velocities();
  auto& cur = out.current();
  auto& nxt = out.next();
  auto& alive = out.alive();
  p.resize(2 * un);
  v.resize(2 * un);
  cur.resize(un);
  nxt.resize(un);
  alive.resize(un);
  for (std::size_t k = 0; k < un; ++k) {
    const int i = static_cast<int>(k);
    p[2 * k] = w.positions()[k].x();
    p[2 * k + 1] = w.positions()[k].y();
    v[2 * k] = w.velocities()[k].x();
    v[2 * k + 1] = w.velocities()[k].y();
    cur[k] = cell_msg(w.current(i));
    nxt[k] = cell_msg(w.next(i));
    alive[k] = w.alive(i) ? 1 : 0;
  }
  out.covered_cells(w.covered_cells());
  auto& covered = out.covered();
  covered.assign((static_cast<std::size_t>(g.cells()) + 63) / 64, 0);
  std::size_t c = 0;  // Grid::index, row-major
  for (int row = 0; row < g.rows(); ++row)
    for (int col = 0; col < g.cols(); ++col, ++c)
      covered[c / 64] |= static_cast<std::uint64_t>(w.coverings(Cell{row, col}) > 0) << (c % 64);
  auto& links = out.links();
  std::size_t pairs = 0;
  for (int i = 0; i < n; ++i)
    for (int j : w.neighbours(i)) pairs += j > i ? 1 : 0;
  links.resize(3 * pairs);
  std::size_t at = 0;
  for (int i = 0; i < n; ++i)
    for (int j : w.neighbours(i)) {
      if (j <= i) continue;
      const LinkFilter::Verdict a = w.position_link(j, i), b = w.position_link(i, j);
      const int state = (a.lost || b.lost) ? 2 : (a.delay_ticks > 0 || b.delay_ticks > 0) ? 1 : 0;
      links[at++] = static_cast<std::int16_t>(i);
      links[at++] = static_cast<std::int16_t>(j);
      links[at++] = static_cast<std::int16_t>(state);
    }
  out.lost_exchanges(static_cast<std::int32_t>(w.lost_exchanges()));
  out.delayed_exchanges(static_cast<std::int32_t>(w.delayed_exchanges()));
  out.lost_positions(static_cast<std::int32_t>(w.lost_positions()));
  out.delayed_positions(static_cast<std::int32_t>(w.delayed_positions()));
}

bool StateBatch::add(const World& w, const Grid& g, std::uint64_t run, std::uint32_t episode) {
  auto& states = m_.states();
  if (n_ == 0) m_.header(stamp(run, episode, w.tick(), kSenderWorld));
  if (n_ == states.size()) states.emplace_back();
  msg::WorldState& st = states[n_++];
  st.header(stamp(run, episode, w.tick(), kSenderWorld));
  world_state_msg(w, g, st);
  return n_ >= capacity_;
}

msg::WorldStates& StateBatch::sample() {
  // A batch cut short (the episode's end) drops the states it did not fill this time, and
  // every batch the relayed samples it did not.
  if (m_.states().size() > n_) m_.states().resize(n_);
  if (m_.relayed().size() > relayed_) m_.relayed().resize(relayed_);
  return m_;
}

void StateBatch::clear() {
  n_ = 0;
  relayed_ = 0;
}

std::uint8_t relayed_code(TopicId id) {
  return id == TopicId::Request ? 1 : id == TopicId::Decision ? 2 : 0;
}
bool relayed_topic(std::uint8_t code, TopicId& id) {
  if (code == 1) id = TopicId::Request;
  else if (code == 2) id = TopicId::Decision;
  else return false;
  return true;
}

void StateBatch::relay(TopicId id, int agent, const void* sample, std::uint64_t log_ns, std::uint64_t publish_ns) {
  fdds::TypeSupport& type = id == TopicId::Request ? request_type_ : decision_type_;
  if (type.empty()) type = topic(id).make_type();
  void* d = const_cast<void*>(sample);
  const std::uint32_t size = type->getSerializedSizeProvider(d)();
  if (payload_.max_size < size) payload_.reserve(size);
  payload_.length = 0;
  if (!type->serialize(d, &payload_)) throw DdsError("a sample of " + topic(id).name(agent) + " could not be serialized for observers");
  auto& all = m_.relayed();
  if (relayed_ == all.size()) all.emplace_back();
  msg::RelayedSample& r = all[relayed_++];
  r.topic(relayed_code(id));
  r.agent(static_cast<std::int16_t>(agent));
  r.log_ns(log_ns);
  r.publish_ns(publish_ns);
  r.cdr().assign(payload_.data, payload_.data + payload_.length);
}

EpisodeResult result_of(const msg::EpisodeReport& m, const Scenario& s, const Grid& g, const std::vector<Vec2>& starts,
                        std::vector<std::vector<int>>& final_neighbours) {
  const int n = s.agents.count;
  check_finite(m.T(), "episode report: T");
  check_range(m.ticks(), 1, kMaxEpisodeTicks + 1, "episode report: ticks");
  if (m.T() < 0 || std::fabs(m.T() - ((m.ticks() - 1) * s.motion.dt + s.episode.init_time)) > 1e-6 * (1 + m.T()))
    throw BadSample("episode report: T = " + std::to_string(m.T()) + " is not its tick count's time");
  if (std::isnan(m.min_separation())) throw BadSample("episode report: min_separation is not a number");
  EpisodeResult r;
  r.T = m.T();
  r.covered = m.covered();
  r.ticks = m.ticks();
  r.hash = m.trajectory_hash();
  r.T_min = t_min(g, n, s.motion.v_max);
  r.R = team_reward(s.reward, r.covered, r.T, r.T_min);
  r.min_separation = m.min_separation();
  r.min_separation_tick = m.min_separation_tick();
  r.near_miss_ticks = m.near_miss_ticks();
  r.decisions = m.decisions();
  r.conflicts = m.conflicts();
  r.unresolved_conflicts = m.unresolved_conflicts();
  r.diagonal_moves = m.diagonal_moves();
  r.rounds = m.rounds();
  r.agents.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) r.agents[static_cast<std::size_t>(i)].start = starts[static_cast<std::size_t>(i)];
  const auto& v = m.visits();
  if (v.size() % 5 != 0) throw BadSample("episode report: visits list of " + std::to_string(v.size()) + " values");
  for (std::size_t k = 0; k < v.size(); k += 5) {
    if (v[k] < 0 || v[k] >= n) throw BadSample("episode report: visit of agent " + std::to_string(v[k]));
    msg::GammaCell c;
    c.row(static_cast<std::int16_t>(v[k + 1]));
    c.col(static_cast<std::int16_t>(v[k + 2]));
    r.agents[static_cast<std::size_t>(v[k])].visits.push_back(Visit{v[k + 3], cell_of(c, g, "episode report"), v[k + 4]});
    r.repeat_visits += v[k + 4] > 0;
  }
  final_neighbours = neighbours_of(m.final_neighbours(), n, "episode report");
  const auto& lost = m.lost_agents();
  if (lost.size() % 3 != 0) throw BadSample("episode report: lost agents list of " + std::to_string(lost.size()) + " values");
  for (std::size_t k = 0; k < lost.size(); k += 3) {
    if (lost[k] < 0 || lost[k] >= n || lost[k + 2] < 1 || lost[k + 2] > 3 || lost[k + 1] < 0 || lost[k + 1] >= r.ticks)
      throw BadSample("episode report: lost agent entry (" + std::to_string(lost[k]) + ", " + std::to_string(lost[k + 1]) +
                     ", " + std::to_string(lost[k + 2]) + ")");
    r.lost_agents.push_back(LostAgent{lost[k], static_cast<int>(m.header().episode()), lost[k + 1], static_cast<LossCause>(lost[k + 2])});
  }
  r.episode = static_cast<int>(m.header().episode());
  r.lost_exchanges = m.lost_exchanges();
  r.delayed_exchanges = m.delayed_exchanges();
  r.lost_positions = m.lost_positions();
  r.delayed_positions = m.delayed_positions();
  return r;
}

EpisodeStart start_of(const msg::EpisodeControl& c, int agents) {
  EpisodeStart e;
  if (static_cast<std::uint32_t>(c.mode()) > static_cast<std::uint32_t>(msg::MODE_GREEDY_BEST))
    throw BadSample("mode " + std::to_string(static_cast<std::uint32_t>(c.mode())));
  const auto& v = c.starts();
  if (static_cast<int>(v.size()) != 2 * agents)
    throw BadSample(std::to_string(v.size()) + " start values for " + std::to_string(agents) + " agents");
  e.episode = c.header().episode();
  e.process_faults = c.process_faults();
  if (c.learned() > kMaxLearnedEpisodes)
    throw BadSample("learned " + std::to_string(c.learned()) + " learning episodes, above " + std::to_string(kMaxLearnedEpisodes));
  e.learned = c.learned();
  e.alive.assign(static_cast<std::size_t>(agents), 0);
  for (std::int16_t a : c.alive()) {
    if (a < 0 || a >= agents) throw BadSample("alive agent " + std::to_string(a) + " does not exist");
    e.alive[static_cast<std::size_t>(a)] = 1;
  }
  for (int i = 0; i < agents; ++i) {
    const double x = v[2 * static_cast<std::size_t>(i)], y = v[2 * static_cast<std::size_t>(i) + 1];
    if (!std::isfinite(x) || !std::isfinite(y)) throw BadSample("start of agent " + std::to_string(i) + " is not finite");
    e.starts.emplace_back(x, y);
  }
  e.mode = mode_of(c.mode());
  return e;
}

RewardIn reward_of(const msg::EpisodicReward& m, const Scenario& s) {
  const int n = s.agents.count;
  RewardIn r;
  check_finite(m.R(), "episodic reward: R");
  check_finite(m.T(), "episodic reward: T");
  if (m.R() < 0 || m.R() > s.reward.r_ref) throw BadSample("episodic reward: R outside 0..r_ref");
  check_range(m.ticks(), 1, kMaxEpisodeTicks + 1, "episodic reward: ticks");
  r.learners.assign(static_cast<std::size_t>(n), 0);
  for (std::int16_t a : m.learners()) {
    check_range(a, 0, n - 1, "episodic reward: learner");
    r.learners[static_cast<std::size_t>(a)] = 1;
  }
  r.final_neighbours = neighbours_of(m.final_neighbours(), n, "episodic reward");
  r.R = m.R();
  r.T = m.T();
  r.ticks = m.ticks();
  return r;
}

void check_status(const msg::AgentStatus& st) {
  if (static_cast<std::uint32_t>(st.kind()) > static_cast<std::uint32_t>(msg::STATUS_SAVED))
    throw BadSample("kind " + std::to_string(static_cast<std::uint32_t>(st.kind())));
}

void check_xi_query(const msg::XiQuery& q, int self, int words) {
  if (q.to() != self) throw BadSample("a ξ query addressed to agent " + std::to_string(q.to()));
  if (static_cast<int>(q.key().size()) != words || q.action() < 1 || q.action() > 9 || !std::isfinite(q.reward()))
    throw BadSample("key of " + std::to_string(q.key().size()) + " words, action " + std::to_string(q.action()) +
                   ", or a reward that is not a number");
}

void check_xi_answer(const msg::XiAnswer& a, int self) {
  if (a.to() != self) throw BadSample("a ξ answer addressed to agent " + std::to_string(a.to()));
  if (!std::isfinite(a.xi())) throw BadSample("ξ is not a finite number");
}

}  // namespace uavcov::dds
