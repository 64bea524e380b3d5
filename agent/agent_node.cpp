// `uavcov agent --id I` (agent_process.h): the transport around one AgentCore. What the agent
// decides and learns, and in which order, is the core's (common/include/uavcov/agent_core.h);
// here are only who answers when, and what crosses the wire.
#include <spdlog/spdlog.h>

#include <signal.h>

#include <atomic>
#include <cmath>
#include <exception>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include "uavcov/agent/agent_process.h"
#include "uavcov/agent_core.h"
#include "uavcov/dds/follower.h"
#include "uavcov/dds/inbox.h"
#include "uavcov/dds/security.h"
#include "uavcov/faults.h"
#include "uavcov/learners.h"
#include "uavcov/persist.h"
#include "uavcov/training.h"

namespace uavcov::runtime {
namespace {

// MC-Q's (5.2) over DDS, the asking side: every question of an update out at once, then the
// answers, matched by query number. A query topic per asked agent and an answer topic per
// asker: nobody hears the others'.
class DdsPeers : public PeersAllAtOnce {
 public:
  DdsPeers(dds::Bus& bus, int id, int agents, int words, double deadline, dds::Admission& admission)
      : bus_(bus), id_(id), words_(words), deadline_(deadline), admission_(admission), answer_(bus, id, admission) {
    for (int j = 0; j < agents; ++j)
      query_.push_back(j == id ? dds::Writer<dds::TopicId::XiQuery>() : dds::Writer<dds::TopicId::XiQuery>(bus, j));
  }
  void need(dds::MatchList& m) const {
    for (std::size_t j = 0; j < query_.size(); ++j)
      if (query_[j]) m.need(query_[j].get(), 1, dds::security::agent_identity(static_cast<int>(j)));
    m.need(answer_.get(), static_cast<int>(query_.size()) - 1);
  }
  void xi_all(const int* neighbours, int count, XiWhen when, const std::uint64_t* key, int action, double reward,
              std::vector<char>& experienced, std::vector<double>& out) const override {
    experienced.assign(static_cast<std::size_t>(count), 0);
    out.assign(static_cast<std::size_t>(count), 0.0);
    std::vector<std::uint64_t> ids(static_cast<std::size_t>(count));
    const std::uint64_t run = admission_.run();
    for (int k = 0; k < count; ++k) {  // every question first ...
      msg::XiQuery q;
      q.header(dds::stamp(run, 0, when.tick, static_cast<std::int16_t>(id_)));
      q.to(static_cast<std::int16_t>(neighbours[k]));
      ids[static_cast<std::size_t>(k)] = ++count_;
      q.query(count_);
      q.learner_episode(when.episode);
      q.learner_tick(when.tick);
      q.key(std::vector<std::uint64_t>(key, key + words_));
      q.action(static_cast<std::uint8_t>(action));
      q.reward(reward);
      query_[static_cast<std::size_t>(neighbours[k])].send(q);
    }
    int got = 0;  // ... then the answers, matched by query number
    dds::WaitWatch watch(deadline_);
    while (got < count) {
      answer_.take([&](const msg::XiAnswer& a, const dds::From& from) {
        if (!from.bound) throw dds::BadSample("not an agent of this run");
        dds::check_xi_answer(a, id_);
        for (int k = 0; k < count; ++k) {
          if (ids[static_cast<std::size_t>(k)] != a.query()) continue;
          // Only the neighbour asked answers its question.
          if (a.header().sender() != neighbours[k])
            throw dds::BadSample("not the answer of agent " + std::to_string(neighbours[k]));
          experienced[static_cast<std::size_t>(k)] = a.experienced();
          out[static_cast<std::size_t>(k)] = a.xi();
          ids[static_cast<std::size_t>(k)] = 0;
          ++got;
        }
      });
      if (got == count) break;
      bus_.check_stop();
      // A neighbour whose process is gone (its participant's lease lapsed, as the world and
      // the coordinator see it) will not answer: not waited for.
      for (int k = 0; k < count; ++k)
        if (ids[static_cast<std::size_t>(k)] != 0 && bus_.gone(admission_.at(dds::Members::agent(neighbours[k])))) {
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
      answer_.get()->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 50'000'000));
    }
  }

 private:
  dds::Bus& bus_;
  int id_;
  int words_;
  double deadline_;
  dds::Admission& admission_;
  mutable dds::Inbox<dds::TopicId::XiAnswer> answer_;
  mutable std::uint64_t count_ = 0;
  mutable std::set<int> gone_warned_;
  std::vector<dds::Writer<dds::TopicId::XiQuery>> query_;  // by asked agent
};

// MC-Q's (5.2) over DDS, the answering side, on Fast DDS's listener thread: answers from
// the table as of the asker's moment (McqLearner::xi_at), while this agent decides. It
// outlives the participant; after close() no callback touches anything but itself.
class XiServer : public dds::fdds::DataReaderListener {
 public:
  XiServer(int id, McqLearner& l) : id_(id), learner_(l) {}
  // The endpoints, made once the participant is: queries are answered from then on.
  void open(dds::Bus& bus, dds::Admission& admission, int agents) {
    std::lock_guard<std::mutex> l(mu_);
    for (int j = 0; j < agents; ++j)
      answer_.push_back(j == id_ ? dds::Writer<dds::TopicId::XiAnswer>() : dds::Writer<dds::TopicId::XiAnswer>(bus, j));
    queries_ = dds::Inbox<dds::TopicId::XiQuery>(bus, id_, admission, dds::Bind::Known, this);
    open_ = true;
  }
  void need(dds::MatchList& m) const {
    for (std::size_t j = 0; j < answer_.size(); ++j)
      if (answer_[j]) m.need(answer_[j].get(), 1, dds::security::agent_identity(static_cast<int>(j)));
  }
  void close() {
    std::lock_guard<std::mutex> l(mu_);
    open_ = false;
  }
  void on_data_available(dds::fdds::DataReader*) override {
    std::lock_guard<std::mutex> l(mu_);
    if (!open_) return;
    queries_.take([&](const msg::XiQuery& q, const dds::From& from) {
      if (!from.bound) return;  // before this agent's run: nobody of it can ask yet
      dds::check_xi_query(q, id_, learner_.keys().words());
      const int asker = q.header().sender();
      double xi = 0;
      const bool experienced =
          learner_.xi_at(XiWhen{q.learner_episode(), q.learner_tick()}, q.key().data(), q.action(), q.reward(), xi);
      msg::XiAnswer a;
      a.header(dds::stamp(q.header().run(), 0, q.header().tick(), static_cast<std::int16_t>(id_)));
      a.to(q.header().sender());
      a.query(q.query());
      a.experienced(experienced);
      a.xi(xi);
      // On Fast DDS's listener thread: nothing may be thrown here; the asker counts a missing
      // answer as not experienced after its deadline.
      if (!answer_[static_cast<std::size_t>(asker)].try_send(a))
        spdlog::error("Fast DDS refused to write the ξ answer to agent {}", asker);
    });
  }

 private:
  int id_;
  McqLearner& learner_;
  std::mutex mu_;
  bool open_ = false;
  std::vector<dds::Writer<dds::TopicId::XiAnswer>> answer_;  // by asker
  dds::Inbox<dds::TopicId::XiQuery> queries_;
};

// The learner of `algo` (null for the sweep planner), seeded as in the in-process Team, and
// its table from a checkpoint (--load) before joining: a bad one is refused up front.
std::unique_ptr<Learner> make_learner(const Scenario& s, const Grid& g, const AgentJob& job) {
  std::unique_ptr<Learner> l;
  if (job.algo == Algorithm::Mcq) l = std::make_unique<McqLearner>(s, g, job.id);
  if (job.algo == Algorithm::Miq) l = std::make_unique<MiqLearner>(s, g, job.id, s.seed);
  if (l && !job.load.empty()) {
    const CheckpointInfo c = read_checkpoint(job.load, job.algo, s);
    const std::string file = agent_table_file(job.load, job.id, c.episodes());
    QTableHeader got;
    QTable t = load_qtable(file, learner_header(*l, job.algo, s, 0), l->keys().words(), &got);
    restore_learner(*l, std::move(t), got);
    spdlog::info("loaded {} ({} entries, {} learning episodes)", file, l->table().size(), got.episodes);
  }
  return l;
}

}  // namespace

const Scenario& checked(const Scenario& s, const AgentJob& job) {
  if (job.id < 0 || job.id >= s.agents.count)
    throw ScenarioError("--id: agent " + std::to_string(job.id) + " does not exist (agents.count = " +
                        std::to_string(s.agents.count) + ")");
  return s;
}

// The agent's state belongs to whichever thread holds `state_mu`: the main loop, or Fast
// DDS's listener thread answering a request (docs/architecture.md, "Who answers"). What the
// listeners touch is declared before the participant, which goes first: a late callback finds
// `closing` set instead of state that is gone.
struct AgentProcess::Impl : dds::fdds::DataReaderListener {
  Impl(const Scenario& sc, int domain, const AgentJob& j, const dds::Seams& seams);
  ~Impl() override;
  int run();
  void on_data_available(dds::fdds::DataReader*) override;  // the world's requests

  // What becomes of a request: answered or dropped (Done), or kept for later (Keep: its
  // episode has not started here, or it is the main thread's to answer).
  enum class Fate { Done, Keep };
  Fate handle(const msg::DecisionRequest& m, const dds::From& from, bool on_listener);
  // The requests now in the reader: each answered at once when it can be, else kept.
  void take_requests(bool on_listener);
  // Answers the kept requests that can be now; true when some are left for the main thread.
  bool answer(bool on_listener);
  void start(const dds::EpisodeStart& e);
  void checkpoint(std::uint64_t want);
  void take_rewards();
  [[noreturn]] void scripted_kill(const msg::Stamp& h);

  const Scenario& s;
  const AgentJob job;
  const int id;
  const Grid grid;
  const int domain;
  std::mutex state_mu;
  std::atomic<bool> closing{false};
  std::exception_ptr listener_failed;
  AgentCore core;
  dds::Admission admission;
  std::unique_ptr<XiServer> server;  // MC-Q's ξ answers, on the listener thread too
  dds::Bus bus;
  dds::RunFollower follower;
  dds::Heartbeats hb;
  dds::Writer<dds::TopicId::Decision> decisions;
  dds::Writer<dds::TopicId::Status> status;
  dds::Inbox<dds::TopicId::Reward> rewards;
  dds::Inbox<dds::TopicId::Request> requests;
  std::unique_ptr<DdsPeers> peers;
  dds::MatchList needed;

  std::uint32_t episode = 0;
  bool in_episode = false;
  const ProcessSchedule schedule;
  ProcessSchedule::Stall stall;
  std::vector<NeighbourView> views;
  std::vector<CellSet> maps;
  std::vector<char> alive;  // the request's alive set
  struct Pending {
    msg::DecisionRequest m;
    dds::From from;
  };
  std::vector<Pending> pending;
  msg::GammaDecision out;  // the answer, its map's storage reused
  std::vector<std::uint64_t> saved;  // checkpoint generations this agent wrote, newest last
};

AgentProcess::Impl::Impl(const Scenario& sc, int domain, const AgentJob& j, const dds::Seams& seams)
    : s(checked(sc, j)),
      job(j),
      id(j.id),
      grid(s.area.width, s.area.height, s.sensing_radius),
      domain(domain),
      core(grid, id,
           job.untrained ? job.untrained(s, grid, id) : make_untrained_policy(job.algo, s.decision.tie_break, grid, id, &s.motion),
           make_learner(s, grid, job)),
      admission(s.agents.count),
      bus(domain, s.network, dds::security::agent_identity(id), dds::participant_id_of(id), seams),
      follower(bus, admission, static_cast<std::int16_t>(id),
               dds::contract_of(s, "agent " + std::to_string(id), algorithm_name(job.algo))),
      hb(bus, admission, 0, s.network.deadline),
      decisions(bus, id),
      status(bus, id),
      rewards(bus, -1, admission),
      requests(bus, id, admission, dds::Bind::Known, this),
      schedule(s) {
  // Without DDS Security an outsider's refused sample ends the run (inbox.h).
  admission.set_strict(!s.network.security_enabled);
  core.set_keep_best(s.training.keep_best);
  bus.set_guard([this] { admission.check(); });
  if (McqLearner* mcq = core.mcq()) {
    peers = std::make_unique<DdsPeers>(bus, id, s.agents.count, mcq->keys().words(), s.network.deadline, admission);
    mcq->set_peers(peers.get());
    server = std::make_unique<XiServer>(id, *mcq);
    server->open(bus, admission, s.agents.count);
  }
  // Ready only once every writer has matched its readers (see world_node.cpp).
  follower.need(needed);
  needed.need(decisions.get(), 1, "world");
  needed.need(status.get(), 1, "coordinator");
  needed.need(requests.get(), 1, "world");
  needed.need(rewards.get(), 1, "coordinator");
  needed.need_observed(status.get(), 1, s.network.observers);
  if (peers) {
    peers->need(needed);
    server->need(needed);
  }
}

AgentProcess::Impl::~Impl() {
  {
    std::lock_guard<std::mutex> l(state_mu);
    closing = true;
  }
  if (server) server->close();
}

void AgentProcess::Impl::on_data_available(dds::fdds::DataReader*) {
  if (closing) return;
  std::unique_lock<std::mutex> lock(state_mu, std::try_to_lock);
  if (!lock.owns_lock()) {  // the main thread is busy: it takes the request when it is done
    bus.wake();
    return;
  }
  if (closing || listener_failed) return;
  try {  // nothing may be thrown into Fast DDS: the main thread rethrows it
    take_requests(true);
    if (answer(true)) bus.wake();
  } catch (...) {
    listener_failed = std::current_exception();
    bus.wake();
  }
}

void AgentProcess::Impl::take_requests(bool on_listener) {
  // Only the world's participant may ask this agent (the admission refuses and counts a flood
  // from elsewhere, never queues it). A request is answered from the reader's sample when it
  // can be (nothing waits before it); else it waits, copied: before the run's start reached
  // us the world is not known yet, and a bounded few are kept (the world may hear the
  // coordinator before we do).
  requests.take([&](const msg::DecisionRequest& m, const dds::From& from) {
    if (pending.empty() && handle(m, from, on_listener) == Fate::Done) return;
    if (pending.size() >= 64) throw dds::BadSample("more than 64 waiting for their episode");
    pending.push_back(Pending{m, from});
  });
}

void AgentProcess::Impl::scripted_kill(const msg::Stamp& h) {
  spdlog::warn("scripted kill (faults.processes): agent {} ends itself at episode {} tick {}", id, h.episode(), h.tick());
  spdlog::default_logger()->flush();
  proc::note_place(h.episode(), h.tick());
  proc::write_exit_record(128 + SIGKILL, "scripted-kill", "faults.processes kills agent " + std::to_string(id));
  ::raise(SIGKILL);
  for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
}

AgentProcess::Impl::Fate AgentProcess::Impl::handle(const msg::DecisionRequest& m, const dds::From& from, bool on_listener) {
  const auto& h = m.header();
  const std::uint64_t run = admission.run();
  if (run == 0 || h.episode() >= follower.next_episode()) return Fate::Keep;  // its episode has not started here yet
  // Now the world is known: a request kept before the start from someone else goes.
  if (!from.bound && !admission.is(dds::Members::world(), from.participant)) {
    requests.refuse(from, "not the participant of the world in this run");
    return Fate::Done;
  }
  if (h.run() != run || h.episode() != episode || !in_episode) return Fate::Done;  // stale
  if (m.reason() == msg::REASON_KILLED && m.agent() == id) scripted_kill(h);
  // The main thread stalls (the participant's threads go on, as in a process whose main
  // loop hangs), and answers what may wait on the network: MC-Q's learning asks its
  // neighbours, whose answers this listener thread itself delivers.
  const bool stalls = stall.tick >= 0 && h.tick() >= stall.tick;
  if (on_listener && (stalls || core.asks_peers())) return Fate::Keep;
  if (stalls) {
    spdlog::warn("scripted stall (faults.processes): {} s of wall time at episode {} tick {}", stall.seconds, h.episode(),
                 h.tick());
    std::this_thread::sleep_for(std::chrono::duration<double>(stall.seconds));
    stall = ProcessSchedule::Stall{};
  }
  DecisionRequest req;
  try {
    req = dds::request_of(m, grid, s.agents.count, id, views, maps, alive);
  } catch (const dds::BadSample& e) {  // the world's own request, malformed: refused, and the world hears nothing
    requests.refuse(from, e.what());
    return Fate::Done;
  }
  proc::note_place(h.episode(), h.tick());
  const Decision d = core.decide(req);
  out.header(dds::stamp(run, episode, h.tick(), static_cast<std::int16_t>(id)));
  dds::decision_msg(d, core.map(), m.round(), out);
  decisions.send(out);
  return Fate::Done;
}

bool AgentProcess::Impl::answer(bool on_listener) {
  bool left = false;
  for (std::size_t k = 0; k < pending.size();) {
    if (handle(pending[k].m, pending[k].from, on_listener) == Fate::Done) {
      pending.erase(pending.begin() + static_cast<std::ptrdiff_t>(k));
    } else {
      ++k;
      left = true;
    }
  }
  return left;
}

void AgentProcess::Impl::start(const dds::EpisodeStart& e) {
  if (!e.takes_part(id)) {  // lost earlier in the run: this episode goes on without us
    in_episode = false;
    return;
  }
  if (!follower.flown()) {
    spdlog::info("run {:016x}: taking part from episode {}", follower.run(), e.episode);
    // As in-process (Team::save), also for a table loaded with --load or the empty one of a
    // scripted restart's new process.
    core.set_learned(e.learned);
  }
  stall = e.process_faults ? schedule.stall(id, static_cast<int>(e.episode)) : ProcessSchedule::Stall{};
  if (e.mode != EpisodeMode::Untrained && core.learner() == nullptr)
    throw dds::DdsError(std::string("the coordinator started a learning or greedy episode, but --algo ") +
                        algorithm_name(job.algo) + " does not learn");
  core.start(static_cast<int>(e.episode), e.mode, e.starts, e.alive);
  episode = e.episode;
  in_episode = true;
}

void AgentProcess::Impl::checkpoint(std::uint64_t want) {
  if (job.save.empty()) throw dds::DdsError("the coordinator asked for a checkpoint, but this agent has no --save folder");
  if (core.learner() == nullptr) throw dds::DdsError("the coordinator asked for a checkpoint, but this agent does not learn");
  const std::uint64_t learned = core.learned();
  if (want != learned)
    throw dds::DdsError("the coordinator asked for a checkpoint of " + std::to_string(want) +
                        " learning episodes; this agent's table holds " + std::to_string(learned));
  core.settle();  // MC-Q's deferred terminal updates: every neighbour has asked by now
  const std::string file = agent_table_file(job.save, id, learned);
  save_qtable(file, core.learner()->table(), learner_header(*core.learner(), job.algo, s, learned));
  // Keep this generation and the one before: the coordinator may not have committed this one yet.
  if (saved.empty() || saved.back() != learned) saved.push_back(learned);
  if (saved.size() > 2) saved.erase(saved.begin());
  remove_other_tables(job.save, id, saved);
  spdlog::info("saved {}", file);
  msg::AgentStatus done;
  done.header(dds::stamp(follower.run(), follower.next_episode(), -1, static_cast<std::int16_t>(id)));
  done.kind(msg::STATUS_SAVED);
  done.learned(learned);
  status.send(done);
}

void AgentProcess::Impl::take_rewards() {
  rewards.take([&](const msg::EpisodicReward& m, const dds::From& from) {
    if (!from.bound) return;  // before our run
    if (m.header().episode() != episode || !in_episode) return;  // stale
    const dds::RewardIn r = dds::reward_of(m, s);
    if (!r.learners[static_cast<std::size_t>(id)]) {  // lost in this episode: it does not learn from it
      in_episode = false;
      return;
    }
    if (bus.seams().events) bus.seams().events->reward(id, episode);
    core.learn(r.R, r.T, r.ticks, r.final_neighbours[static_cast<std::size_t>(id)]);
    in_episode = false;
    spdlog::debug("episode {}: R = {}, T = {} s; {} Q entries", episode, r.R, r.T, core.entries());
    msg::AgentStatus done;
    done.header(dds::stamp(admission.run(), episode, r.ticks - 1, static_cast<std::int16_t>(id)));
    done.kind(msg::STATUS_LEARNED);
    done.learned(core.learned());
    done.q_entries(core.entries());
    done.q_checksum(core.checksum());
    done.rejected(admission.rejected().json());
    status.send(done);
  });
}

int AgentProcess::Impl::run() {
  spdlog::info("agent {} ({}) on domain {}: waiting for the coordinator", id, algorithm_name(job.algo), domain);
  dds::WaitWatch discovery(s.network.discovery_timeout);
  for (;;) {
    std::unique_lock<std::mutex> lock(state_mu);
    if (listener_failed) std::rethrow_exception(listener_failed);
    if (!follower.flown()) {  // before flying only (a restart's process is bound first): nothing of this in the tick loop
      // A process joining a run under way (a restart) waits three times as long: the world's
      // and the agents' threads are busy with the episodes, and under load their handshakes
      // with it took more than 4 s (three new participants in a row, then none left).
      // Once every endpoint it needs has matched it has said it is ready (its joins say so):
      // a handshake still pending with a process it exchanges nothing with is no reason to
      // start again, and a new participant then would leave the coordinator flying the old
      // one (seen in CI: a restart's process said ready, then started again, and the run
      // went on without it).
      const bool ready = bus.ready(needed);
      if (!ready) bus.check_start(needed, dds::hang_seconds(s.agents.count) * (follower.run_under_way() ? 3 : 1));
      follower.announce(ready);
    }
    const bool on = follower.poll([&](const dds::EpisodeStart& e) { start(e); },
                                  [&](std::uint64_t want) { checkpoint(want); });
    if (!on) {
      const dds::Rejections& rejected = admission.rejected();
      spdlog::info("run over{}", rejected.total() > 0 ? "; refused " + std::to_string(rejected.total()) + " samples: " + rejected.json() : "");
      if (bus.seams().events) bus.seams().events->run_over("agent " + std::to_string(id));
      return 0;
    }
    take_requests(false);
    answer(false);
    take_rewards();
    bus.check_stop();
    hb.beat();
    if (admission.run() != 0) {
      const std::string doing = in_episode ? "in episode " + std::to_string(episode) : std::string("between episodes");
      hb.check(dds::kSenderWorld, doing);
      hb.check(dds::kSenderCoordinator, doing);
    } else if (discovery.expired()) {
      throw dds::PeerSilent("no run started within network.discovery_timeout = " +
                                std::to_string(s.network.discovery_timeout) + " s",
                            "coordinator");
    }
    lock.unlock();
    // Until it flies it announces its join every 200 ms; then nothing of its own is due sooner
    // than a deadline's check, and whatever it waits for wakes it.
    bus.wait(follower.flown() ? 0.5 : 0.1);
  }
}

AgentProcess::AgentProcess(const Scenario& s, int domain, const AgentJob& job, const dds::Seams& seams)
    : impl_(std::make_unique<Impl>(s, domain, job, seams)) {}
AgentProcess::~AgentProcess() = default;
int AgentProcess::run() { return impl_->run(); }
void AgentProcess::stop() { impl_->bus.stop(); }

}  // namespace uavcov::runtime
