// What the world and every agent process do alike with the coordinator: announce their
// contract (Join) until a run starts, bind the coordinator and the run, learn who is who
// (the members table), and hand on each episode start and checkpoint request once, in
// order, until the run is over; and the heartbeats of the world and the coordinator.
#pragma once
#include <chrono>
#include <functional>
#include <vector>

#include "uavcov/dds/convert.h"
#include "uavcov/dds/inbox.h"
#include "uavcov/dds/trust.h"
#include "uavcov/training.h"

namespace uavcov::dds {

// The heartbeats of the world and the coordinator (docs/architecture.md, "Faults and
// deadlines"): each beats every 0.25 s from its main loop; every process hears them and
// knows how long ago each one last showed progress. Once `members` binds them, only their
// participants' heartbeats count.
//
// The deadlines are layered so that the process next to a silent one speaks first and names
// it: a wait for a direct answer (a ξ answer) lasts network.deadline; a wait for an answer
// that may itself wait on a peer (the world's wait for decisions, the coordinator's for
// statuses) one second more; a heartbeat is stale two seconds after network.deadline.
class Heartbeats {
 public:
  // `self`: the sender of this process's heartbeats (kSenderWorld, kSenderCoordinator), or
  // 0 for a process that only listens.
  Heartbeats(Bus& bus, Admission& admission, std::int16_t self, double deadline);
  // Sends a heartbeat if 0.25 s passed since the last (a no-op for listeners), then takes
  // the heartbeats heard. Call it from every loop of the main thread.
  void beat(std::uint64_t run = 0, std::uint32_t episode = 0, std::int32_t tick = -1);
  // Throws PeerSilent if `sender` (world or coordinator) has been heard and has stayed
  // silent longer than the stale limit; `doing` says what this process waits for.
  void check(std::int16_t sender, const std::string& doing);
  // A heartbeat of the sender has been heard.
  bool heard(std::int16_t sender) const;
  // The world's last heartbeat was about run `run` and an episode after `episode`: it has
  // finished `episode` and waits for the next.
  bool world_past(std::uint64_t run, std::uint32_t episode) const {
    return heard_world_ && world_run_ == run && world_episode_ > episode;
  }
  // A coordinator other than `self` that started earlier beats on this domain (a run is on it).
  bool other_coordinator(const Prefix& self, Prefix& other) const;
  static double stale_after(double deadline) { return deadline + 2.0; }
  static double relay_deadline(double deadline) { return deadline + 1.0; }
  static double direct_deadline(double deadline) { return deadline; }

 private:
  Writer<TopicId::Heartbeat> writer_;
  Inbox<TopicId::Heartbeat> inbox_;
  std::int16_t self_;
  double deadline_;
  std::chrono::steady_clock::time_point sent_{}, world_{}, coordinator_{}, called_{};
  bool heard_world_ = false, heard_coordinator_ = false;
  std::uint64_t world_run_ = 0;
  std::uint32_t world_episode_ = 0;
  std::uint64_t since_;  // this process's start (ns since 1970), sent with each heartbeat
  std::vector<std::pair<Prefix, std::uint64_t>> coordinators_;  // every coordinator participant heard, with its start
};

class RunFollower {
 public:
  // `self`: kSenderWorld or the agent id. The follower reads the episode controls and writes
  // this role's join with `contract` (topics from the table); `admission` learns the run and
  // its members from the first start that binds this participant.
  RunFollower(Bus& bus, Admission& admission, std::int16_t self, Contract contract);

  // Announces the contract every 200 ms (once the join writer has matched the coordinator)
  // until this process flies in an episode, saying whether `matched` holds (every writer of
  // the caller has matched its readers). A restarted agent's new process is bound to the run
  // by the start after its first join and flies only once a join of it said ready: it goes
  // on announcing while bound.
  void announce(bool matched);
  // Takes the episode controls; calls `on_start` for each new episode start and
  // `on_checkpoint(learned)` for a checkpoint request. Rules: the run is that of the first
  // start heard whose members table binds this very participant to its role (the world, or
  // this agent: at episode 0, or later for an agent that rejoins after a restart), and the
  // coordinator is the participant that wrote it; from then on only that participant's
  // controls of that run count (the admission refuses and counts the others); episode
  // numbers only grow, a start of an earlier or the same episode is a repeat (dropped);
  // nothing after "run over" counts; a malformed control of the coordinator is refused and
  // counted. Returns false once the coordinator has ended the run.
  bool poll(const std::function<void(const EpisodeStart&)>& on_start,
            const std::function<void(std::uint64_t learned)>& on_checkpoint = {});

  std::uint64_t run() const { return admission_.run(); }
  // This process has flown in an episode of the run (the world: from the first start); set
  // once `on_start` of that episode has returned, so `on_start` sees its first flight.
  bool flown() const { return flown_; }
  // A start of this run's coordinator that does not bind this process was seen: the fleet is
  // flying without it (a restarted agent's new process joins a run under way).
  bool run_under_way() const { return under_way_; }
  std::uint32_t next_episode() const { return next_; }
  // Who is who in this run (the last start's table).
  const Members& members() const { return members_; }
  // The endpoints a process needs matched before it is ready (MatchList).
  void need(MatchList& m) const;

 private:
  Admission& admission_;
  Inbox<TopicId::Control> control_;
  Writer<TopicId::Join> join_;
  std::int16_t self_;
  int agents_;
  Prefix me_;
  Contract contract_;
  Members members_;
  std::uint32_t next_ = 0;
  bool over_ = false;
  bool flown_ = false;
  bool under_way_ = false;
  std::chrono::steady_clock::time_point announced_{};
};

}  // namespace uavcov::dds
