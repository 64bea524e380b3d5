// The run follower's rules (follower.h), on a DDS domain of this test's own: which episode
// controls a world or agent process acts on.
#include <catch2/catch.hpp>

#include <cmath>
#include <thread>

#include "uavcov/dds/follower.h"

using namespace uavcov;
using namespace uavcov::dds;

namespace {
msg::EpisodeControl start(std::uint64_t run, std::uint32_t episode, msg::RunMode mode, std::vector<double> starts,
                          std::vector<std::int16_t> alive = {0, 1}) {
  msg::EpisodeControl c;
  c.header(stamp(run, episode, -1, kSenderCoordinator));
  c.command(msg::CONTROL_START);
  c.mode(mode);
  c.starts(std::move(starts));
  c.alive(std::move(alive));
  c.process_faults(true);
  return c;
}
msg::EpisodeControl command(std::uint64_t run, msg::ControlCommand k, std::uint64_t learned = 0) {
  msg::EpisodeControl c;
  c.header(stamp(run, 0, -1, kSenderCoordinator));
  c.command(k);
  c.learned(learned);
  return c;
}
}  // namespace

TEST_CASE("the run follower adopts the first run naming it, hands on each start once and in order, and stops at run over",
          "[follower][dds]") {
  Bus bus(reserve_domain(), NetworkConfig{}, "uavcov follower test");
  auto* wc = bus.writer(kTopicControl, fdds::TypeSupport(new msg::EpisodeControlPubSubType()));
  auto* rc = bus.reader(kTopicControl, fdds::TypeSupport(new msg::EpisodeControlPubSubType()));
  auto* ws = bus.writer(kTopicStatus, fdds::TypeSupport(new msg::AgentStatusPubSubType()));
  for (int k = 0; k < 200 && (matched(wc) < 1 || matched(rc) < 1); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  RunFollower f(rc, ws, 0, 2);
  std::vector<EpisodeStart> got;
  std::vector<std::uint64_t> checkpoints;
  auto poll = [&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    return f.poll([&](const EpisodeStart& e) { got.push_back(e); }, [&](std::uint64_t l) { checkpoints.push_back(l); });
  };
  const std::vector<double> xy = {1, 2, 3, 4};
  // Before any run: a start that does not name this agent and a run over are ignored.
  msg::EpisodeControl early = start(5, 1, msg::MODE_LEARNING, xy, {1}), early_over = command(5, msg::CONTROL_RUN_OVER);
  wc->write(&early);
  wc->write(&early_over);
  CHECK(poll());
  CHECK(f.run() == 0);
  CHECK(got.empty());
  // The first start naming us sets the run; another run's controls are dropped.
  msg::EpisodeControl s0 = start(7, 0, msg::MODE_UNTRAINED, xy);
  wc->write(&s0);
  msg::EpisodeControl other = start(9, 0, msg::MODE_LEARNING, xy);
  wc->write(&other);
  CHECK(poll());
  CHECK(f.run() == 7);
  REQUIRE(got.size() == 1);
  CHECK(got[0].mode == EpisodeMode::Untrained);
  CHECK(got[0].starts[1] == Vec2(3, 4));
  CHECK(got[0].takes_part(0));
  CHECK(got[0].process_faults);
  // A repeat of episode 0 is not a new start; episode numbers only grow: 2 counts (a resumed
  // run jumps), 1 after it is a repeat.
  wc->write(&s0);
  msg::EpisodeControl s2 = start(7, 2, msg::MODE_GREEDY, xy, {1}), s1 = start(7, 1, msg::MODE_LEARNING, xy);
  wc->write(&s2);
  wc->write(&s1);
  CHECK(poll());
  REQUIRE(got.size() == 2);
  CHECK(got[1].episode == 2);
  CHECK(got[1].mode == EpisodeMode::Greedy);
  CHECK_FALSE(got[1].takes_part(0));  // lost: episode 2 goes on without us
  CHECK(got[1].takes_part(1));
  CHECK(f.next_episode() == 3);
  // A checkpoint request is handed on with its episode count.
  msg::EpisodeControl ck = command(7, msg::CONTROL_CHECKPOINT, 41);
  wc->write(&ck);
  CHECK(poll());
  CHECK(checkpoints == std::vector<std::uint64_t>{41});
  // Malformed controls of our run are refused, naming what is wrong.
  msg::EpisodeControl bad_mode = start(7, 3, static_cast<msg::RunMode>(9), xy);
  wc->write(&bad_mode);
  CHECK_THROWS_WITH(poll(), "episode control from the coordinator: mode 9");
  msg::EpisodeControl bad_starts = start(7, 3, msg::MODE_LEARNING, {1, 2, 3});
  wc->write(&bad_starts);
  CHECK_THROWS_WITH(poll(), "episode control from the coordinator: 3 start values for 2 agents");
  msg::EpisodeControl nan_start = start(7, 3, msg::MODE_LEARNING, {1, 2, std::nan(""), 4});
  wc->write(&nan_start);
  CHECK_THROWS_WITH(poll(), "episode control from the coordinator: start of agent 1 is not finite");
  // Run over ends it; nothing after counts.
  msg::EpisodeControl over = command(7, msg::CONTROL_RUN_OVER);
  wc->write(&over);
  msg::EpisodeControl late = start(7, 4, msg::MODE_LEARNING, xy);
  wc->write(&late);
  CHECK_FALSE(poll());
  CHECK(got.size() == 2);
}
