// `uavcov agent --id I` (agent_process.h).
#include <spdlog/spdlog.h>

#include <signal.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include "uavcov/agent/agent_process.h"
#include "uavcov/dds/follower.h"
#include "uavcov/dds/security.h"
#include "uavcov/faults.h"
#include "uavcov/learners.h"
#include "uavcov/persist.h"
#include "uavcov/training.h"

namespace uavcov::runtime {
namespace {

// MC-Q's (5.2) over DDS, the asking side: every question of an update out at once, then the
// answers, matched by query number.
class DdsPeers : public PeerTables {
 public:
  // A query topic per asked agent and an answer topic per asker: nobody hears the others'.
  DdsPeers(dds::Bus& bus, int id, int agents, double deadline, const std::atomic<std::uint64_t>& run,
           const dds::SharedMembers& members, dds::Rejections& rejected)
      : bus_(bus), id_(id), deadline_(deadline), run_(run), members_(members), rejected_(rejected) {
    for (int j = 0; j < agents; ++j)
      query_.push_back(j == id ? nullptr
                               : bus.writer(dds::agent_topic(dds::kTopicXiQuery, j),
                                            dds::fdds::TypeSupport(new msg::XiQueryPubSubType())));
    answer_ = bus.reader(dds::agent_topic(dds::kTopicXiAnswer, id), dds::fdds::TypeSupport(new msg::XiAnswerPubSubType()),
                         nullptr);
  }
  void need(dds::MatchList& m) const {
    for (std::size_t j = 0; j < query_.size(); ++j)
      if (query_[j]) m.need(query_[j], 1, dds::security::agent_identity(static_cast<int>(j)));
    m.need(answer_, static_cast<int>(query_.size()) - 1);
  }
  bool xi(int neighbour, XiWhen when, const std::uint64_t* key, int action, double reward, double& out) const override {
    std::vector<char> seen;
    std::vector<double> values;
    xi_all(&neighbour, 1, when, key, action, reward, seen, values);
    out = values[0];
    return seen[0] != 0;
  }
  void xi_all(const int* neighbours, int count, XiWhen when, const std::uint64_t* key, int action, double reward,
              std::vector<char>& experienced, std::vector<double>& out) const override {
    experienced.assign(static_cast<std::size_t>(count), 0);
    out.assign(static_cast<std::size_t>(count), 0.0);
    std::vector<std::uint64_t> ids(static_cast<std::size_t>(count));
    for (int k = 0; k < count; ++k) {  // every question first ...
      msg::XiQuery q;
      q.header(dds::stamp(run_, 0, when.tick, static_cast<std::int16_t>(id_)));
      q.to(static_cast<std::int16_t>(neighbours[k]));
      ids[static_cast<std::size_t>(k)] = ++count_;
      q.query(count_);
      q.learner_episode(when.episode);
      q.learner_tick(when.tick);
      q.key(std::vector<std::uint64_t>(key, key + words_));
      q.action(static_cast<std::uint8_t>(action));
      q.reward(reward);
      dds::send(query_[static_cast<std::size_t>(neighbours[k])], q);
    }
    int got = 0;  // ... then the answers, matched by query number
    dds::WaitWatch watch(deadline_);
    while (got < count) {
      msg::XiAnswer a;
      dds::fdds::SampleInfo info;
      while (answer_->take_next_sample(&a, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        const dds::Prefix from = dds::prefix_of(info);
        const std::string who = "sender " + std::to_string(a.header().sender()) + " (participant " + dds::show(from) + ")";
        for (int k = 0; k < count; ++k) {
          if (ids[static_cast<std::size_t>(k)] != a.query()) continue;
          // Only the neighbour asked answers, from its own participant, with a number.
          if (a.header().sender() != neighbours[k] || !members_.is(dds::Members::agent(neighbours[k]), from) ||
              a.to() != id_ || a.header().run() != run_) {
            rejected_.add("ξ answer", who, "not the answer of agent " + std::to_string(neighbours[k]) + " of this run");
            continue;
          }
          if (!std::isfinite(a.xi())) {
            rejected_.add("ξ answer", who, "ξ is not a finite number");
            continue;
          }
          experienced[static_cast<std::size_t>(k)] = a.experienced();
          out[static_cast<std::size_t>(k)] = a.xi();
          ids[static_cast<std::size_t>(k)] = 0;
          ++got;
        }
      }
      if (got == count) break;
      bus_.check_stop();
      // A neighbour whose process is gone (its participant's lease lapsed, as the world and
      // the coordinator see it) will not answer: not waited for.
      for (int k = 0; k < count; ++k)
        if (ids[static_cast<std::size_t>(k)] != 0 && bus_.gone(members_.at(dds::Members::agent(neighbours[k])))) {
          if (gone_warned_.insert(neighbours[k]).second)
            spdlog::warn("agent {} is gone (its participant's lease lapsed): its experience is counted as not "
                         "experienced while it is",
                         neighbours[k]);
          ids[static_cast<std::size_t>(k)] = 0;
          ++got;
        }
      if (got == count) break;
      auto silent = [&] {
        std::string who;
        for (int k = 0; k < count; ++k)
          if (ids[static_cast<std::size_t>(k)] != 0) who += (who.empty() ? "" : ", ") + ("agent " + std::to_string(neighbours[k]));
        return who;
      };
      watch.note([&] { return silent() + " to answer a ξ query"; });
      if (watch.expired()) {
        // A neighbour that died or stalled meanwhile: its experience is not heard (5.2 sums
        // over those that answer); the world loses it when it next has to decide.
        spdlog::warn("{} did not answer the ξ queries of this update within network.deadline: counted as not "
                     "experienced",
                     silent());
        return;
      }
      answer_->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 50'000'000));
    }
  }
  void set_words(int w) { words_ = w; }

 private:
  dds::Bus& bus_;
  int id_;
  double deadline_;
  const std::atomic<std::uint64_t>& run_;
  const dds::SharedMembers& members_;
  dds::Rejections& rejected_;
  int words_ = 0;
  mutable std::uint64_t count_ = 0;
  mutable std::set<int> gone_warned_;
  std::vector<dds::fdds::DataWriter*> query_;  // by asked agent
  dds::fdds::DataReader* answer_;
};

// MC-Q's (5.2) over DDS, the answering side, on Fast DDS's listener thread: answers from
// the table as of the asker's moment (McqLearner::xi_at), while this agent decides.
class XiServer : public dds::fdds::DataReaderListener {
 public:
  XiServer(int id, McqLearner& l, const std::atomic<std::uint64_t>& run, const dds::SharedMembers& members,
           dds::Rejections& rejected)
      : id_(id), learner_(l), run_(run), members_(members), rejected_(rejected) {}
  void set_writers(std::vector<dds::fdds::DataWriter*> w) { answer_ = std::move(w); }
  void need(dds::MatchList& m) const {
    for (std::size_t j = 0; j < answer_.size(); ++j)
      if (answer_[j]) m.need(answer_[j], 1, dds::security::agent_identity(static_cast<int>(j)));
  }
  // After close() no callback touches anything but this object (which outlives the participant).
  void close() {
    std::lock_guard<std::mutex> l(mu_);
    closed_ = true;
  }
  void on_data_available(dds::fdds::DataReader* reader) override {
    std::lock_guard<std::mutex> l(mu_);
    if (closed_) return;
    msg::XiQuery q;
    dds::fdds::SampleInfo info;
    while (reader->take_next_sample(&q, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      const int asker = q.header().sender();
      const dds::Prefix from = dds::prefix_of(info);
      const std::string who = "sender " + std::to_string(asker) + " (participant " + dds::show(from) + ")";
      if (run_ == 0 || q.header().run() != run_) continue;  // before our run, or another
      if (asker < 0 || asker >= static_cast<int>(answer_.size()) || answer_[static_cast<std::size_t>(asker)] == nullptr ||
          !members_.is(dds::Members::agent(asker), from) || q.to() != id_) {
        rejected_.add("ξ query", who, "not a neighbour of this run");
        continue;
      }
      msg::XiAnswer a;
      a.header(dds::stamp(run_, 0, q.header().tick(), static_cast<std::int16_t>(id_)));
      a.to(q.header().sender());
      a.query(q.query());
      double xi = 0;
      bool experienced = false;
      if (static_cast<int>(q.key().size()) != learner_.keys().words() || q.action() < 1 || q.action() > 9 ||
          !std::isfinite(q.reward())) {
        rejected_.add("ξ query", who, "key of " + std::to_string(q.key().size()) + " words, action " +
                                          std::to_string(q.action()) + ", or a reward that is not a number");
        continue;
      } else {
        experienced = learner_.xi_at(XiWhen{q.learner_episode(), q.learner_tick()}, q.key().data(), q.action(),
                                     q.reward(), xi);
      }
      a.experienced(experienced);
      a.xi(xi);
      // On Fast DDS's listener thread: nothing may be thrown here; the asker counts a missing
      // answer as not experienced after its deadline.
      if (!answer_[static_cast<std::size_t>(asker)]->write(&a))
        spdlog::error("Fast DDS refused to write the ξ answer to agent {}", asker);
    }
  }

 private:
  int id_;
  McqLearner& learner_;
  const std::atomic<std::uint64_t>& run_;
  const dds::SharedMembers& members_;
  dds::Rejections& rejected_;
  std::vector<dds::fdds::DataWriter*> answer_;  // by asker
  std::mutex mu_;
  bool closed_ = false;
};

// The world's decision requests, answered on Fast DDS's listener thread the moment they
// arrive (docs/architecture.md, "Synchronisation cost"): `on_data` is set before the reader
// is made, and the listener outlives the participant.
class RequestListener : public dds::fdds::DataReaderListener {
 public:
  std::function<void(dds::fdds::DataReader*)> on_data;
  void on_data_available(dds::fdds::DataReader* r) override { on_data(r); }
};
}  // namespace

int run_agent(const Scenario& s, int domain, const AgentJob& job) {
  const int id = job.id;
  const Algorithm algo = job.algo;
  if (id < 0 || id >= s.agents.count)
    throw ScenarioError("--id: agent " + std::to_string(id) + " does not exist (agents.count = " +
                        std::to_string(s.agents.count) + ")");
  const Grid grid(s.area.width, s.area.height, s.sensing_radius);
  std::atomic<std::uint64_t> run{0};
  // The untrained policy, and the learner (seeded as in the in-process Team); the sweep
  // planner has none.
  std::unique_ptr<Learner> learner_owned;
  if (algo == Algorithm::Mcq)
    learner_owned = std::make_unique<McqLearner>(s, grid, id);
  else if (algo == Algorithm::Miq)
    learner_owned = std::make_unique<MiqLearner>(s, grid, id, s.seed);
  Learner* learner = learner_owned.get();
  // The run's learning episodes behind the table, as a checkpoint names it: the coordinator
  // tells the count with each start, and the first start this process flies sets it.
  std::uint64_t learned = 0;
  if (!job.load.empty()) {  // before joining: a bad checkpoint is refused up front
    const CheckpointInfo c = read_checkpoint(job.load, algo, s);
    const std::string file = agent_table_file(job.load, id, c.episodes());
    QTableHeader got;
    QTable t = load_qtable(file, learner_header(*learner, algo, s, 0), learner->keys().words(), &got);
    restore_learner(*learner, std::move(t), got);
    spdlog::info("loaded {} ({} entries, {} learning episodes)", file, learner->table().size(), got.episodes);
  }

  // A test hook: UAVCOV_TEST_DIE_AT_REWARD=<id>:<episode> makes agent <id> die (SIGKILL) when
  // the episodic reward of <episode> reaches it, before it confirms it: a death between
  // episodes, which only the coordinator is waiting on (tests/test_dds.cpp).
  int die_at_reward = -1;
  if (const char* h = std::getenv("UAVCOV_TEST_DIE_AT_REWARD")) {
    int who = -1, ep = -1;
    if (std::sscanf(h, "%d:%d", &who, &ep) == 2 && who == id) die_at_reward = ep;
  }
  // The agent's state belongs to whichever thread holds `state_mu`: the main loop, or Fast
  // DDS's listener thread answering a request. Declared before the participant, so that a
  // late callback finds `closing` set instead of state that is gone.
  std::mutex state_mu;
  bool closing = false;
  RequestListener request_listener;
  std::unique_ptr<XiServer> server;  // MC-Q's ξ answers, on the listener thread too
  dds::Bus bus(domain, s.network, dds::security::agent_identity(id), dds::participant_id_of(id));
  auto* control = bus.reader(dds::kTopicControl, dds::fdds::TypeSupport(new msg::EpisodeControlPubSubType()));
  auto* rewards = bus.reader(dds::kTopicReward, dds::fdds::TypeSupport(new msg::EpisodicRewardPubSubType()));
  auto* decisions = bus.writer(dds::agent_topic(dds::kTopicDecision, id),
                               dds::fdds::TypeSupport(new msg::GammaDecisionPubSubType()));
  auto* status = bus.writer(dds::agent_topic(dds::kTopicStatus, id), dds::fdds::TypeSupport(new msg::AgentStatusPubSubType()));
  auto* join = bus.writer(dds::join_topic(id), dds::fdds::TypeSupport(new msg::JoinPubSubType()));
  dds::Rejections rejected;
  dds::SharedMembers members(s.agents.count);

  Brain untrained(grid, id, make_untrained_policy(algo, s.decision.tie_break, grid, id));
  std::unique_ptr<DdsPeers> peers;
  McqLearner* mcq = dynamic_cast<McqLearner*>(learner);
  if (mcq != nullptr) {
    peers = std::make_unique<DdsPeers>(bus, id, s.agents.count, s.network.deadline, run, members, rejected);
    peers->set_words(mcq->keys().words());
    mcq->set_peers(peers.get());
    server = std::make_unique<XiServer>(id, *mcq, run, members, rejected);
    std::vector<dds::fdds::DataWriter*> answers;
    for (int j = 0; j < s.agents.count; ++j)
      answers.push_back(j == id ? nullptr
                                : bus.writer(dds::agent_topic(dds::kTopicXiAnswer, j),
                                             dds::fdds::TypeSupport(new msg::XiAnswerPubSubType())));
    server->set_writers(std::move(answers));
    bus.reader(dds::agent_topic(dds::kTopicXiQuery, id), dds::fdds::TypeSupport(new msg::XiQueryPubSubType()), server.get());
  }
  std::unique_ptr<Brain> learning_owned =
      learner_owned ? std::make_unique<Brain>(grid, id, std::move(learner_owned)) : nullptr;
  Brain* brain = nullptr;
  spdlog::info("agent {} ({}) on domain {}: waiting for the coordinator", id, algorithm_name(algo), domain);

  std::uint32_t episode = 0;
  bool in_episode = false;
  const ProcessSchedule schedule(s);
  ProcessSchedule::Stall stall;
  std::vector<NeighbourView> views;
  std::vector<CellSet> maps;
  std::vector<char> alive;  // the request's alive set
  struct Pending {
    msg::DecisionRequest m;
    dds::Prefix from;
  };
  std::vector<Pending> pending;
  std::vector<std::uint64_t> saved;  // checkpoint generations this agent wrote, newest last
  dds::RunFollower follower(control, join, static_cast<std::int16_t>(id), s.agents.count, bus.prefix(),
                            dds::contract_of(s, "agent " + std::to_string(id), algorithm_name(algo)), rejected);
  dds::Heartbeats hb(bus, 0, s.network.deadline, &follower.members());
  std::exception_ptr listener_failed;
  auto take_requests = [&](dds::fdds::DataReader* r) {
    // Requests of an episode whose start has not reached us yet wait (the world may hear the
    // coordinator before we do); requests of older episodes or runs are dropped.
    dds::drain_info<msg::DecisionRequest>(r, [&](const msg::DecisionRequest& m, const dds::fdds::SampleInfo& info) {
      // Kept only from the world's participant: nobody else may ask this agent (a flood of
      // requests from elsewhere is refused and counted, never queued).
      const dds::Prefix from = dds::prefix_of(info);
      if (run != 0 && !follower.members().is(dds::Members::world(), from)) {
        rejected.add("decision request", "sender " + std::to_string(m.header().sender()) + " (participant " +
                                             dds::show(from) + ")",
                     "not the world of this run");
        return;
      }
      if (m.agent() != id || (run != 0 && m.header().run() != run)) return;
      // Before the run's start reached us, the world is not known yet: keep a bounded few.
      if (pending.size() >= 64) {
        rejected.add("decision request", "participant " + dds::show(from), "more than 64 waiting for their episode");
        return;
      }
      pending.push_back(Pending{m, from});
    });
  };
  // Answers the pending requests whose episode has started here; true when some are left
  // for the main thread.
  auto answer = [&](bool on_listener) {
    bool left = false;
    for (std::size_t k = 0; k < pending.size();) {
      const msg::DecisionRequest& m = pending[k].m;
      const auto& h = m.header();
      if (run == 0 || h.episode() >= follower.next_episode()) {  // its episode has not started here yet
        ++k;
        left = true;
        continue;
      }
      // Now the world is known: a request kept before the start from someone else goes.
      if (!follower.members().is(dds::Members::world(), pending[k].from)) {
        rejected.add("decision request", "participant " + dds::show(pending[k].from), "not the world of this run");
        pending.erase(pending.begin() + static_cast<std::ptrdiff_t>(k));
        continue;
      }
      if (h.run() != run || h.episode() != episode || !in_episode) {
        pending.erase(pending.begin() + static_cast<std::ptrdiff_t>(k));  // stale
        continue;
      }
      if (m.reason() == msg::REASON_KILLED) {
        spdlog::warn("scripted kill (faults.processes): agent {} ends itself at episode {} tick {}", id, h.episode(),
                     h.tick());
        spdlog::default_logger()->flush();
        ::raise(SIGKILL);
      }
      // The main thread stalls (the participant's threads go on, as in a process whose main
      // loop hangs), and answers what may wait on the network: MC-Q's learning asks its
      // neighbours, whose answers this listener thread itself delivers.
      if (on_listener && ((stall.tick >= 0 && h.tick() >= stall.tick) ||
                          (mcq != nullptr && brain == learning_owned.get() && learner->training()))) {
        ++k;
        left = true;
        continue;
      }
      if (stall.tick >= 0 && h.tick() >= stall.tick) {
        spdlog::warn("scripted stall (faults.processes): {} s of wall time at episode {} tick {}", stall.seconds,
                     h.episode(), h.tick());
        std::this_thread::sleep_for(std::chrono::duration<double>(stall.seconds));
        stall = ProcessSchedule::Stall{};
      }
      DecisionRequest req;
      try {
        req = dds::request_of(m, grid, s.agents.count, id, views, maps, alive);
      } catch (const dds::DdsError& e) {  // the world's own request, malformed: refused, and the world hears nothing
        rejected.add("decision request", "the world (participant " + dds::show(pending[k].from) + ")", e.what());
        pending.erase(pending.begin() + static_cast<std::ptrdiff_t>(k));
        continue;
      }
      // The deferred updates of earlier ticks (none for MI-Q). MC-Q's updates of this tick stay
      // deferred, as in-process until the tick's end: a neighbour asking at this tick must not
      // see them, and a conflict re-plan later in the tick redoes them.
      if (mcq != nullptr && brain == learning_owned.get())
        mcq->commit_before_tick(h.tick());
      else
        brain->policy().commit();
      const Decision d = brain->decide(req);
      msg::GammaDecision out;
      out.header(dds::stamp(run, episode, h.tick(), static_cast<std::int16_t>(id)));
      dds::decision_msg(d, brain->map(), m.round(), out);
      dds::send(decisions, out);
      pending.erase(pending.begin() + static_cast<std::ptrdiff_t>(k));
    }
    return left;
  };
  request_listener.on_data = [&](dds::fdds::DataReader* r) {
    std::unique_lock<std::mutex> lock(state_mu, std::try_to_lock);
    if (!lock.owns_lock()) {  // the main thread is busy: it takes the request when it is done
      bus.wake();
      return;
    }
    if (closing || listener_failed) return;
    try {  // nothing may be thrown into Fast DDS: the main thread rethrows it
      take_requests(r);
      if (answer(true)) bus.wake();
    } catch (...) {
      listener_failed = std::current_exception();
      bus.wake();
    }
  };
  auto* requests = bus.reader(dds::request_topic(id), dds::fdds::TypeSupport(new msg::DecisionRequestPubSubType()),
                              &request_listener);
  // On the way out (a return or an exception), before the state goes: no callback touches it.
  struct Closing {
    std::mutex& mu;
    bool& closing;
    std::unique_ptr<XiServer>& server;
    ~Closing() {
      {
        std::lock_guard<std::mutex> l(mu);
        closing = true;
      }
      if (server) server->close();
    }
  } closing_guard{state_mu, closing, server};
  dds::WaitWatch discovery(s.network.discovery_timeout);
  // Ready only once every writer has matched its readers (see world_node.cpp).
  dds::MatchList needed;
  needed.need(decisions, 1, "world");
  needed.need(status, 1, "coordinator");
  needed.need(join, 1, "coordinator");
  needed.need(control, 1, "coordinator");
  needed.need(requests, 1, "world");
  needed.need(rewards, 1, "coordinator");
  if (peers) {
    peers->need(needed);
    server->need(needed);
  }
  for (;;) {
    std::unique_lock<std::mutex> lock(state_mu);
    if (listener_failed) std::rethrow_exception(listener_failed);
    if (!follower.flown()) {  // before flying only (a restart's process is bound first): nothing of this in the tick loop
      bus.check_start(needed, dds::hang_seconds(s.agents.count));
      follower.announce(needed.check());
    }
    const bool on = follower.poll(
        [&](const dds::EpisodeStart& e) {
          if (!e.takes_part(id)) {  // lost earlier in the run: this episode goes on without us
            in_episode = false;
            return;
          }
          if (!follower.flown()) {
            spdlog::info("run {:016x}: taking part from episode {}", follower.run(), e.episode);
            // As in-process (Team::save), also for a table loaded with --load or the empty
            // one of a scripted restart's new process.
            learned = e.learned;
          }
          members.set(follower.members());
          stall = e.process_faults ? schedule.stall(id, static_cast<int>(e.episode)) : ProcessSchedule::Stall{};
          if (e.mode != EpisodeMode::Untrained && learner == nullptr)
            throw dds::DdsError(std::string("the coordinator started a learning or greedy episode, but --algo ") +
                                algorithm_name(algo) + " does not learn");
          brain = e.mode == EpisodeMode::Untrained ? &untrained : learning_owned.get();
          if (learner != nullptr) learner->set_training(e.mode == EpisodeMode::Learning);
          brain->reset(grid.nearest(e.starts[static_cast<std::size_t>(id)]), static_cast<int>(e.episode), e.starts,
                       e.alive);
          episode = e.episode;
          in_episode = true;
        },
        [&](std::uint64_t want) {
          if (job.save.empty())
            throw dds::DdsError("the coordinator asked for a checkpoint, but this agent has no --save folder");
          if (want != learned)
            throw dds::DdsError("the coordinator asked for a checkpoint of " + std::to_string(want) +
                                " learning episodes; this agent's table holds " + std::to_string(learned));
          learning_owned->policy().commit();  // MC-Q's deferred terminal updates: every neighbour has asked by now
          const std::string file = agent_table_file(job.save, id, learned);
          save_qtable(file, learner->table(), learner_header(*learner, algo, s, learned));
          // Keep this generation and the one before: the coordinator may not have committed this one yet.
          if (saved.empty() || saved.back() != learned) saved.push_back(learned);
          if (saved.size() > 2) saved.erase(saved.begin());
          remove_other_tables(job.save, id, saved);
          spdlog::info("saved {}", file);
          msg::AgentStatus done;
          done.header(dds::stamp(follower.run(), follower.next_episode(), -1, static_cast<std::int16_t>(id)));
          done.kind(msg::STATUS_SAVED);
          done.learned(learned);
          dds::send(status, done);
        });
    if (!on) {
      spdlog::info("run over{}", rejected.total() > 0 ? "; refused " + std::to_string(rejected.total()) + " samples: " + rejected.json() : "");
      return 0;
    }
    run = follower.run();
    take_requests(requests);
    answer(false);
    dds::drain_info<msg::EpisodicReward>(rewards, [&](const msg::EpisodicReward& m, const dds::fdds::SampleInfo& info) {
      const auto& h = m.header();
      const dds::Prefix from = dds::prefix_of(info);
      const std::string who = "sender " + std::to_string(h.sender()) + " (participant " + dds::show(from) + ")";
      if (run == 0) return;
      if (!follower.members().is(dds::Members::coordinator(), from)) {
        rejected.add("episodic reward", who, "not the coordinator of this run");
        return;
      }
      if (h.run() != run || h.episode() != episode || !in_episode) return;  // stale
      std::vector<std::vector<int>> nb;
      bool learner_now = false;
      try {
        dds::check_finite(m.R(), "episodic reward: R");
        dds::check_finite(m.T(), "episodic reward: T");
        if (m.R() < 0 || m.R() > s.reward.r_ref) throw dds::DdsError("episodic reward: R outside 0..r_ref");
        dds::check_range(m.ticks(), 1, kMaxEpisodeTicks + 1, "episodic reward: ticks");
        for (std::int16_t a : m.learners()) {
          dds::check_range(a, 0, s.agents.count - 1, "episodic reward: learner");
          learner_now = learner_now || a == id;
        }
        nb = dds::neighbours_of(m.final_neighbours(), s.agents.count, "episodic reward");
      } catch (const dds::DdsError& e) {
        rejected.add("episodic reward", who, e.what());
        return;
      }
      if (!learner_now) {  // lost in this episode: it does not learn from it
        in_episode = false;
        return;
      }
      if (static_cast<int>(episode) == die_at_reward) {
        spdlog::warn("test hook UAVCOV_TEST_DIE_AT_REWARD: agent {} dies at the reward of episode {}", id, episode);
        spdlog::default_logger()->flush();
        ::raise(SIGKILL);
      }
      EpisodeEnd end;
      end.R = m.R();
      end.T = m.T();
      end.ticks = m.ticks();
      end.neighbours = nb[static_cast<std::size_t>(id)].data();
      end.neighbour_count = static_cast<int>(nb[static_cast<std::size_t>(id)].size());
      brain->policy().commit();
      brain->policy().end_episode(end);
      learned += learner != nullptr && learner->training();
      // MC-Q's terminal updates stay deferred: a neighbour's own terminal update may still
      // ask for our table as it was before them (in-process: all agents' end_episode, then
      // all commits). They are applied when the next episode starts.
      if (mcq == nullptr) brain->policy().commit();
      in_episode = false;
      const std::size_t entries = learner != nullptr ? learner->table().size() : 0;
      spdlog::debug("episode {}: R = {}, T = {} s; {} Q entries", episode, m.R(), m.T(), entries);
      msg::AgentStatus done;
      done.header(dds::stamp(run, episode, m.ticks() - 1, static_cast<std::int16_t>(id)));
      done.kind(msg::STATUS_LEARNED);
      done.learned(learned);
      done.q_entries(entries);
      done.q_checksum(mcq ? mcq->checksum_with_pending() : learner != nullptr ? table_checksum(learner->table()) : 0);
      done.rejected(rejected.json());
      dds::send(status, done);
    });
    bus.check_stop();
    hb.beat();
    if (run != 0) {
      hb.check(dds::kSenderWorld, in_episode ? "in episode " + std::to_string(episode) : std::string("between episodes"));
      hb.check(dds::kSenderCoordinator, in_episode ? "in episode " + std::to_string(episode) : std::string("between episodes"));
    } else if (discovery.expired()) {
      throw dds::PeerSilent("no run started within network.discovery_timeout = " +
                                std::to_string(s.network.discovery_timeout) + " s",
                            "coordinator");
    }
    lock.unlock();
    bus.wait(0.1);
  }
}

}  // namespace uavcov::runtime
