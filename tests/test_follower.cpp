// The run follower's rules (follower.h), on a DDS domain of this test's own: which episode
// controls a world or agent process acts on, and whose.
#include <catch2/catch.hpp>

#include <cmath>
#include <thread>

#include "helpers.h"
#include "uavcov/dds/follower.h"

using namespace uavcov;
using namespace uavcov::dds;

namespace {
msg::EpisodeControl start(std::uint64_t run, std::uint32_t episode, msg::RunMode mode, std::vector<double> starts,
                          const Members& m, std::vector<std::int16_t> alive = {0, 1}) {
  msg::EpisodeControl c;
  c.header(stamp(run, episode, -1, kSenderCoordinator));
  c.command(msg::CONTROL_START);
  c.mode(mode);
  c.starts(std::move(starts));
  c.alive(std::move(alive));
  c.process_faults(true);
  c.members(m.bytes());
  return c;
}
msg::EpisodeControl command(std::uint64_t run, msg::ControlCommand k, std::uint64_t learned = 0) {
  msg::EpisodeControl c;
  c.header(stamp(run, 0, -1, kSenderCoordinator));
  c.command(k);
  c.learned(learned);
  return c;
}
// Until `w` has matched the follower's control reader and that reader `w` (3 s at most).
void wait_matched(fdds::DataWriter* w, const RunFollower&, MatchList& needs) {
  for (int k = 0; k < 300 && (matched(w) < 1 || needs.missing().find("uavcov_episode_control") != std::string::npos); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
}
}  // namespace

TEST_CASE("the run follower binds the coordinator of the first start naming it, hands on each start once and in order, "
          "refuses other writers and stops at run over",
          "[follower][dds]") {
  const int domain = reserve_domain();
  Bus agent(domain, uavcov::test::plain_network(), "uavcov follower test agent");
  Bus coordinator(domain, uavcov::test::plain_network(), "uavcov follower test coordinator");
  Bus intruder(domain, uavcov::test::plain_network(), "uavcov follower test intruder");
  Admission admission(2);
  const Rejections& rejected = admission.rejected();
  RunFollower f(agent, admission, 0, contract_of(Scenario{}, "agent 0", "miq"));
  MatchList follower_needs;
  f.need(follower_needs);
  auto* wc = coordinator.writer(topic(TopicId::Control));
  auto* wi = intruder.writer(topic(TopicId::Control));
  wait_matched(wc, f, follower_needs);
  wait_matched(wi, f, follower_needs);
  Members m(2), other(2);
  m.bind(Members::coordinator(), coordinator.prefix());
  m.bind(Members::agent(0), agent.prefix());
  other.bind(Members::coordinator(), coordinator.prefix());  // a table without this agent
  std::vector<EpisodeStart> got;
  std::vector<std::uint64_t> checkpoints;
  auto poll = [&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    return f.poll([&](const EpisodeStart& e) { got.push_back(e); }, [&](std::uint64_t l) { checkpoints.push_back(l); });
  };
  const std::vector<double> xy = {1, 2, 3, 4};
  // Before any run: a start whose table does not bind this agent, and a run over, are ignored.
  msg::EpisodeControl early = start(5, 0, msg::MODE_LEARNING, xy, other), early_over = command(5, msg::CONTROL_RUN_OVER);
  wc->write(&early);
  wc->write(&early_over);
  CHECK(poll());
  CHECK(f.run() == 0);
  CHECK(got.empty());
  // The first start that binds us sets the run and its coordinator.
  msg::EpisodeControl s0 = start(7, 0, msg::MODE_UNTRAINED, xy, m);
  wc->write(&s0);
  CHECK(poll());
  CHECK(f.run() == 7);
  REQUIRE(got.size() == 1);
  CHECK(got[0].mode == EpisodeMode::Untrained);
  CHECK(got[0].starts[1] == Vec2(3, 4));
  CHECK(got[0].takes_part(0));
  CHECK(f.members().is(Members::coordinator(), coordinator.prefix()));
  // An intruder with the right run id is refused and counted; the run goes on.
  msg::EpisodeControl forged = start(7, 1, msg::MODE_LEARNING, xy, m), forged_over = command(7, msg::CONTROL_RUN_OVER);
  wi->write(&forged);
  wi->write(&forged_over);
  CHECK(poll());
  CHECK(got.size() == 1);
  CHECK(rejected.total() == 2);
  CHECK(rejected.json().find("episode control from sender -2 (participant") != std::string::npos);
  // A repeat of episode 0 is not a new start; episode numbers only grow: 2 counts (a resumed
  // run jumps), 1 after it is a repeat.
  wc->write(&s0);
  msg::EpisodeControl s2 = start(7, 2, msg::MODE_GREEDY, xy, m, {1}), s1 = start(7, 1, msg::MODE_LEARNING, xy, m);
  wc->write(&s2);
  wc->write(&s1);
  CHECK(poll());
  REQUIRE(got.size() == 2);
  CHECK(got[1].episode == 2);
  CHECK(got[1].mode == EpisodeMode::Greedy);
  CHECK_FALSE(got[1].takes_part(0));  // lost: episode 2 goes on without us
  CHECK(f.next_episode() == 3);
  // A checkpoint request is handed on with its episode count.
  msg::EpisodeControl ck = command(7, msg::CONTROL_CHECKPOINT, 41);
  wc->write(&ck);
  CHECK(poll());
  CHECK(checkpoints == std::vector<std::uint64_t>{41});
  // Malformed controls of our coordinator are refused and counted, never acted on.
  const long before = rejected.total();
  msg::EpisodeControl bad_mode = start(7, 3, static_cast<msg::RunMode>(9), xy, m);
  msg::EpisodeControl bad_starts = start(7, 3, msg::MODE_LEARNING, {1, 2, 3}, m);
  msg::EpisodeControl nan_start = start(7, 3, msg::MODE_LEARNING, {1, 2, std::nan(""), 4}, m);
  msg::EpisodeControl bad_table = start(7, 3, msg::MODE_LEARNING, xy, m);
  bad_table.members({1, 2, 3});
  for (auto* c : {&bad_mode, &bad_starts, &nan_start, &bad_table}) wc->write(c);
  CHECK(poll());
  CHECK(got.size() == 2);
  CHECK(rejected.total() == before + 4);
  // Run over ends it; nothing after counts.
  msg::EpisodeControl over = command(7, msg::CONTROL_RUN_OVER);
  wc->write(&over);
  msg::EpisodeControl late = start(7, 4, msg::MODE_LEARNING, xy, m);
  wc->write(&late);
  CHECK_FALSE(poll());
  CHECK(got.size() == 2);
}

TEST_CASE("a restarted agent bound by a start it does not fly in goes on announcing its join until it flies",
          "[follower][dds]") {
  // The coordinator binds a lost agent's new process as soon as its first join comes, ready
  // or not, and names it in the next start's table; it lets it fly only once a join says
  // ready. A follower that stopped announcing when the table bound it never said ready, and
  // the coordinator waited out network.discovery_timeout for the scripted restart.
  const int domain = reserve_domain();
  Bus agent(domain, uavcov::test::plain_network(), "uavcov follower test agent");
  Bus coordinator(domain, uavcov::test::plain_network(), "uavcov follower test coordinator");
  Admission admission(2);
  RunFollower f(agent, admission, 0, contract_of(Scenario{}, "agent 0", "miq"));
  MatchList follower_needs;
  f.need(follower_needs);
  auto* wc = coordinator.writer(topic(TopicId::Control));
  auto* rj = coordinator.reader(topic(TopicId::Join), 0);
  wait_matched(wc, f, follower_needs);
  for (int k = 0; k < 300 && matched(rj) < 1; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  Members m(2);
  m.bind(Members::coordinator(), coordinator.prefix());
  m.bind(Members::agent(0), agent.prefix());
  // The joins the coordinator heard since the last call: how many, and whether the last said ready.
  auto joins = [&](bool& ready) {
    int n = 0;
    drain_info<msg::Join>(rj, [&](const msg::Join& j, const fdds::SampleInfo&) {
      ++n;
      ready = j.ready();
    });
    return n;
  };
  auto announce_for = [&](bool matched) {  // a few announcements' worth (one every 200 ms)
    for (int k = 0; k < 5; ++k) {
      f.announce(matched);
      std::this_thread::sleep_for(std::chrono::milliseconds(110));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  };
  auto poll = [&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    return f.poll([](const EpisodeStart&) {});
  };
  bool ready = true;
  announce_for(false);
  CHECK(joins(ready) >= 1);
  CHECK_FALSE(ready);
  // Episode 2 binds this process, but agent 1 flies alone: the restart is later.
  msg::EpisodeControl s2 = start(7, 2, msg::MODE_UNTRAINED, {1, 2, 3, 4}, m, {1});
  wc->write(&s2);
  CHECK(poll());
  CHECK(f.run() == 7);
  announce_for(true);
  CHECK(joins(ready) >= 1);
  CHECK(ready);
  // Once it flies, its join is over.
  msg::EpisodeControl s3 = start(7, 3, msg::MODE_UNTRAINED, {1, 2, 3, 4}, m, {0, 1});
  wc->write(&s3);
  CHECK(poll());
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  joins(ready);  // the last announcements before it flew, however late they came
  announce_for(true);
  CHECK(joins(ready) == 0);
}

TEST_CASE("without security a refused sample of an outsider is an intrusion naming it, a member's only counted",
          "[trust]") {
  using namespace uavcov::dds;
  Admission a(3);
  Members m(3);
  const Prefix world{1}, coordinator{2}, agent0{3}, outsider{9};
  m.bind(Members::world(), world);
  m.bind(Members::coordinator(), coordinator);
  m.bind(Members::agent(0), agent0);
  a.set_members(m);
  a.set_run(7);
  From member{agent0, 0, true};
  a.refuse("γ decision", "uavcov_gamma_decision_0", member, member.name(), "malformed");
  CHECK_NOTHROW(a.check());  // not strict: counted only
  a.set_strict(true);
  a.refuse("γ decision", "uavcov_gamma_decision_0", member, member.name(), "malformed");
  CHECK_NOTHROW(a.check());  // a member's: counted only
  CHECK(a.rejected().total() == 2);
  // A forged sender id that is no role at all: named, no slot looked up.
  From forged{outsider, -100, false};
  a.refuse("γ decision", "uavcov_gamma_decision_0", forged, forged.name(), "claims a sender that may not write it");
  CHECK_THROWS_AS(a.check(), Intrusion);
  CHECK_THROWS_WITH(a.check(), Catch::Matchers::Contains("participant " + show(outsider) + ", not a member of this run") &&
                                   Catch::Matchers::Contains("security.enabled: false"));
  // One claiming a bound role: the member of that role is named too.
  Admission b(3);
  b.set_members(m);
  b.set_strict(true);
  From squatter{outsider, -2, false};
  b.refuse("episode control", "uavcov_episode_control", squatter, squatter.name(), "not the participant of the coordinator");
  CHECK_THROWS_WITH(b.check(), Catch::Matchers::Contains("participant " + show(coordinator) + " is the coordinator in this run"));
}
