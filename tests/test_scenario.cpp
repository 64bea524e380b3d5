#include <catch2/catch.hpp>

#include "helpers.h"
#include "uavcov/scenario.h"

#include <fstream>

using namespace uavcov;
using Catch::Matchers::Contains;

namespace {
std::string error_of(const std::string& yaml, const std::vector<std::string>& sets = {}) {
  try {
    Scenario s = load_scenario_string(yaml, "bad.yaml");
    for (const auto& a : sets) apply_override(s, a);
    s.validate();
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("defaults are the thesis' Tables 6.1-6.3 and §6.1.1", "[scenario]") {
  const Scenario s;
  CHECK(s.area.width == 50);
  CHECK(s.area.height == 50);
  CHECK(s.agents.count == 3);
  CHECK(s.sensing_radius == 4.5);
  CHECK(s.comm_radius == 50);
  CHECK(s.motion.dt == 0.5);
  CHECK(s.motion.v_max == 1.0);
  CHECK(s.motion.d == 7);
  CHECK(s.motion.h == 0.1);
  CHECK(s.motion.c_alpha == 0.5);
  CHECK(s.motion.c1_gamma == 0.5);
  CHECK(s.motion.c2_gamma == 0.8);
  CHECK(s.motion.epsilon == 0.2);
  CHECK(s.reward.r_ref == 64);
  CHECK(s.reward.c_r == 1.0);
  CHECK(s.reward.c1_T == 1.30);
  CHECK(s.reward.c2_T == 1.07);
  CHECK_NOTHROW(s.validate());
}

TEST_CASE("every paper scenario file loads and differs only in r_c", "[scenario]") {
  for (int rc : {10, 20, 30, 40, 50, 60}) {
    const Scenario s = test::paper(rc);
    CHECK(s.comm_radius == rc);
    Scenario d;
    d.comm_radius = rc;
    CHECK(scenario_hash(s) == scenario_hash(d));
  }
  const Scenario f = load_scenario(test::source_dir() + "/scenarios/paper/fixed-start.yaml", {});
  REQUIRE(f.agents.initial_positions.size() == 3);
  CHECK(f.agents.initial_positions[0] == Vec2(21.875, 9.375));
  CHECK(f.agents.initial_positions[1] == Vec2(9.375, 15.625));
  CHECK(f.agents.initial_positions[2] == Vec2(40.625, 40.625));
}

TEST_CASE("YAML and --set set every kind of key", "[scenario]") {
  Scenario s = load_scenario_string(
      "seed: 9\narea: {width: 80, height: 40}\nagents:\n  count: 2\n  initial_positions: [[1, 2], [3.5, 4]]\n"
      "motion: {speed_limit: none, bump_argument: literal}\ndecision: {tie_break: highest_action}\n");
  CHECK(s.seed == 9);
  CHECK(s.area.width == 80);
  CHECK(s.agents.count == 2);
  CHECK(s.agents.initial_positions[1] == Vec2(3.5, 4));
  CHECK(s.motion.speed_limit == SpeedLimit::None);
  CHECK(s.motion.bump_argument == BumpArgument::Literal);
  CHECK(s.decision.tie_break == TieBreak::HighestAction);
  CHECK(s.origin.at("area.width") == "<string>:2:15");
  apply_override(s, "comm.radius=12.5");
  apply_override(s, "agents.initial_positions=[[5, 5], [6, 6]]");
  CHECK(s.comm_radius == 12.5);
  CHECK(s.agents.initial_positions[0] == Vec2(5, 5));
  CHECK(s.origin.at("comm.radius") == "--set comm.radius=12.5");
  CHECK_NOTHROW(s.validate());
}

TEST_CASE("an unknown key is refused with file / line and key", "[scenario][bad-input]") {
  CHECK(error_of("area:\n  width: 50\n  widht: 3\n") ==
        "bad.yaml:3:3: unknown key 'area.widht' (did you mean 'area.width'?)");
  CHECK(error_of("colour: red\n") == "bad.yaml:1:1: unknown key 'colour'");
  CHECK(error_of("", {"comm.raduis=5"}) == "--set comm.raduis=5: unknown key 'comm.raduis' (did you mean 'comm.radius'?)");
  CHECK(error_of("", {"comm.radus=5"}) == "--set comm.radus=5: unknown key 'comm.radus' (did you mean 'comm.radius'?)");
  // A key's last part alone names the key; a section misspelt names the section.
  CHECK(error_of("", {"deadline=5"}) == "--set deadline=5: unknown key 'deadline' (did you mean 'network.deadline'?)");
  CHECK(error_of("", {"radius=5"}) ==
        "--set radius=5: unknown key 'radius' (did you mean 'sensing.radius' or 'comm.radius'?)");
  CHECK(error_of("aera:\n  width: 50\n") == "bad.yaml:1:1: unknown key 'aera' (did you mean 'area'?)");
  CHECK(error_of("", {"comm.radius"}) == "--set comm.radius: expected KEY=VALUE");
}

TEST_CASE("wrong types are refused with the place and the value", "[scenario][bad-input]") {
  CHECK(error_of("area:\n  width: abc\n") == "bad.yaml:2:10: key 'area.width': expected a finite number, got 'abc'");
  CHECK(error_of("agents: {count: 2.5}\n") == "bad.yaml:1:17: key 'agents.count': expected a decimal integer, got '2.5'");
  CHECK(error_of("area: 5\n") == "bad.yaml:1:1: key 'area': expected a section (a map of keys), got '5'");
  CHECK(error_of("motion: {speed_limit: fast}\n") ==
        "bad.yaml:1:23: key 'motion.speed_limit': unknown value 'fast' (allowed: clamp, none)");
  CHECK(error_of("agents: {initial_positions: [[1, 2, 3]]}\n") ==
        "bad.yaml:1:29: key 'agents.initial_positions[0]': expected [x, y], got [1, 2, 3]");
  CHECK(error_of("seed: -4\n") == "bad.yaml:1:7: key 'seed': expected a decimal integer from 0 to 2^64 - 1 without leading zeros, got '-4'");
  CHECK(error_of("", {"comm.radius=[1]"}) ==
        "--set comm.radius=[1]: key 'comm.radius': expected a number, got [1]");
  CHECK(error_of("- 1\n- 2\n") == "bad.yaml:1:1: the scenario must be a map of keys, got [1, 2]");
}

TEST_CASE("malformed YAML is refused with its position", "[scenario][bad-input]") {
  CHECK_THAT(error_of("area: {width: 50\n"), Contains("bad.yaml:") && Contains("malformed YAML"));
  CHECK_THAT(error_of("a: [\n"), Contains("malformed YAML"));
}

TEST_CASE("out-of-range values are refused naming key / value and where it was set", "[scenario][bad-input]") {
  CHECK(error_of("sensing:\n  radius: -1\n") ==
        "bad.yaml:2:11: key 'sensing.radius': value -1 out of range (must be > 0 and <= 10000)");
  CHECK(error_of("agents: {count: 0}\n") ==
        "bad.yaml:1:17: key 'agents.count': value 0 out of range (must be >= 1 and <= 1000)");
  CHECK(error_of("", {"motion.h=1"}) ==
        "--set motion.h=1: key 'motion.h': value 1 out of range (must be > 0 and < 1)");
  CHECK(error_of("comm: {radius: -10}\n") ==
        "bad.yaml:1:16: key 'comm.radius': value -10 out of range (must be >= 0 and <= 1000000)");
  CHECK(error_of("reward: {c1_T: 1.05}\n") ==
        "bad.yaml:1:16: key 'reward.c1_T': value 1.05 must be greater than reward.c2_T = 1.07");
}

TEST_CASE("initial positions must lie inside the area and match N", "[scenario][bad-input]") {
  CHECK(error_of("agents:\n  count: 2\n  initial_positions: [[10, 10], [60, 5]]\n") ==
        "bad.yaml:3:22: key 'agents.initial_positions[1]': value [60, 5] outside the area [0, 50] x [0, 50]");
  CHECK(error_of("agents:\n  initial_positions: [[10, 10]]\n") ==
        "bad.yaml:2:22: key 'agents.initial_positions': 1 positions given but agents.count = 3");
  CHECK(error_of("", {"agents.initial_positions=[[1,1],[2,2],[3,-0.5]]"}) ==
        "--set agents.initial_positions=[[1,1],[2,2],[3,-0.5]]: key 'agents.initial_positions[2]': value [3, "
        "-0.5] outside the area [0, 50] x [0, 50]");
}

TEST_CASE("a sensing radius too large for the area is refused", "[scenario][bad-input]") {
  CHECK(error_of("sensing: {radius: 40}\n") ==
        "bad.yaml:1:19: key 'sensing.radius': value 40 too large for a 50 x 50 m area (gives a 1 x 1 γ map; at "
        "least 2 x 2 is needed)");
  CHECK(error_of("", {"area.height=5"}).find("too large") != std::string::npos);
}

TEST_CASE("network addresses are checked at load time", "[scenario][bad-input]") {
  CHECK(error_of("network: {peers: \"10.0.0.1,10.0.0.x\"}\n") ==
        "bad.yaml:1:18: key 'network.peers': '10.0.0.x' is not an IPv4 address (a.b.c.d, comma-separated)");
  CHECK(error_of("", {"network.discovery_server=10.0.0.1"}) ==
        "--set network.discovery_server=10.0.0.1: key 'network.discovery_server': '10.0.0.1' is not IPv4:PORT or "
        "IPv4:PORT@PREFIX (12 dotted hex bytes)");
  // A secured server's GUID prefix (docs/security.md): 12 dotted hex bytes.
  CHECK(error_of("", {"network.discovery_server=10.0.0.1:11811@9b.c1.80.9f.b0.48.25.ff.38.7f.fc.76"}).empty());
  CHECK(error_of("", {"network.discovery_server=10.0.0.1:11811@9b.c1.80"}) ==
        "--set network.discovery_server=10.0.0.1:11811@9b.c1.80: key 'network.discovery_server': '10.0.0.1:11811@9b.c1.80' "
        "is not IPv4:PORT or IPv4:PORT@PREFIX (12 dotted hex bytes)");
  CHECK(error_of("", {"network.transport=tcp"}) ==
        "--set network.transport=tcp: key 'network.transport': unknown value 'tcp' (allowed: shm_udp, udp)");
  CHECK(error_of("network: {peers: \"10.0.0.1,192.168.1.20\", discovery_server: \"10.0.0.1:11811\"}\n").empty());
}

TEST_CASE("a missing file is refused with its path", "[scenario][bad-input]") {
  CHECK_THROWS_WITH(load_scenario("/nonexistent/x.yaml", {}),
                    "/nonexistent/x.yaml: cannot open scenario file: No such file or directory");
}

TEST_CASE("the scenario hash follows the simulation / not the seed", "[scenario]") {
  Scenario a, b;
  b.seed = 99;
  CHECK(scenario_hash(a) == scenario_hash(b));
  b.comm_radius = 20;
  CHECK(scenario_hash(a) != scenario_hash(b));
}

TEST_CASE("a key given twice is refused, naming both places", "[scenario][bad-input]") {
  CHECK(error_of("comm: {radius: 50, radius: 20}\n") ==
        "bad.yaml:1:20: key 'comm.radius' given twice (first at bad.yaml:1:16)");
  CHECK(error_of("seed: 1\nseed: 2\n") == "bad.yaml:2:1: key 'seed' given twice (first at bad.yaml:1:7)");
  CHECK(error_of("motion: {dt: 0.5}\nmotion: {v_max: 2}\n") ==
        "bad.yaml:2:1: key 'motion' given twice (first at bad.yaml:1:1)");
}

TEST_CASE("values inside a plain range that make no physical sense are refused", "[scenario][bad-input]") {
  CHECK(error_of("", {"motion.d=1e155"}) ==
        "--set motion.d=1e155: key 'motion.d': value 1e+155 out of range (must be > 0 and <= 1000)");
  CHECK(error_of("", {"motion.epsilon=5"}) ==
        "--set motion.epsilon=5: key 'motion.epsilon': value 5 too large for γ cells of 6.25 m (must be <= 0.3125, "
        "a twentieth of the cell side)");
  CHECK(error_of("", {"motion.dt=1e-9"}) ==
        "--set motion.dt=1e-9: key 'motion.dt': value 1e-09 out of range (must be >= 0.001 and <= 5)");
  CHECK(error_of("", {"motion.v_max=1e-300"}) ==
        "--set motion.v_max=1e-300: key 'motion.v_max': value 1e-300 out of range (must be >= 0.01 and <= 100)");
  CHECK(error_of("", {"episode.init_time=1e300"}) ==
        "--set episode.init_time=1e300: key 'episode.init_time': value 1e+300 out of range (must be >= 0 and <= 60)");
  CHECK(error_of("", {"area.width=1e300"}) ==
        "--set area.width=1e300: key 'area.width': value 1e+300 out of range (must be > 0 and <= 100000)");
  // Inside every key's range, together too long: the episode's ticks are bounded.
  CHECK(error_of("", {"motion.dt=0.001", "motion.v_max=0.01"}) ==
        "--set motion.dt=0.001: key 'motion.dt': value 0.001: an episode could last 39375000 ticks (time-out "
        "39375 s over motion.dt = 0.001 s), more than the limit of 2000000");
  // The largest area at the smallest r_s: too many γ cells (the double check cannot overflow).
  CHECK_THAT(error_of("", {"area.width=100000", "area.height=100000", "sensing.radius=1"}),
             Contains("key 'sensing.radius': value 1 too small for a 100000 x 100000 m area"));
  CHECK(error_of("", {"reward.c_r=50"}) ==
        "--set reward.c_r=50: key 'reward.c_r': value 50 out of range (must be >= 0 and <= 2)");
}

TEST_CASE("integers are decimal: no octal, no sign on a seed, no overflow", "[scenario][bad-input]") {
  CHECK(error_of("seed: 010\n") ==
        "bad.yaml:1:7: key 'seed': expected a decimal integer from 0 to 2^64 - 1 without leading zeros, got '010'");
  CHECK(error_of("seed: 0x10\n").find("expected a decimal integer") != std::string::npos);
  CHECK(error_of("seed: 18446744073709551616\n").find("expected a decimal integer") != std::string::npos);
  CHECK(load_scenario_string("seed: 18446744073709551615\n").seed == 18446744073709551615ULL);
  CHECK(error_of("agents: {count: 012}\n") == "bad.yaml:1:17: key 'agents.count': expected a decimal integer, got '012'");
  CHECK(error_of("agents: {count: 99999999999}\n") ==
        "bad.yaml:1:17: key 'agents.count': expected a decimal integer, got '99999999999'");
  std::uint64_t v = 0;
  CHECK(parse_decimal("0", v));
  CHECK(v == 0);
  CHECK_FALSE(parse_decimal("-1", v));
  CHECK_FALSE(parse_decimal("+1", v));
  CHECK_FALSE(parse_decimal(" 1", v));
  CHECK_FALSE(parse_decimal("", v));
}

TEST_CASE("the scenario hash follows every key of the world and none of the others", "[scenario]") {
  const Scenario base;
  for (const KeyInfo& k : scenario_keys()) {
    INFO(k.key);
    const bool outside = k.key == "seed" || k.key.rfind("mcq.", 0) == 0 || k.key.rfind("miq.", 0) == 0 ||
                         k.key.rfind("training.", 0) == 0 || k.key.rfind("record.", 0) == 0 ||
                         k.key.rfind("network.", 0) == 0 || k.key.rfind("security.", 0) == 0;
    // A value other than the default, inside the key's bounds.
    std::string v;
    if (k.key == "agents.initial_positions") v = "[[1,1],[2,2],[3,3]]";
    else if (k.key == "faults.links") v = "[{loss: 0.5}]";
    else if (k.key == "faults.partitions") v = "[{groups: [[0], [1, 2]]}]";
    else if (k.key == "faults.processes") v = "[{agent: 1, kill: {episode: 0, time: 10}}]";
    else if (k.bounds.find(" | ") != std::string::npos) v = k.bounds.substr(k.bounds.rfind(" | ") + 3);
    else if (k.key == "network.peers") v = "10.0.0.1";
    else if (k.key == "network.discovery_server") v = "10.0.0.1:11811";
    else if (k.key == "security.dir") v = "/tmp/uavcov-sec";
    else if (k.key == "agents.count") v = "4";
    else if (k.key == "seed") v = "7";
    Scenario s = base;
    if (k.key == "security.enabled") apply_override(s, "security.dir=/tmp/uavcov-sec");  // it needs a folder
    // The layer's separation changes the world only with the layer on (off: the thesis'
    // model, whose hashes stay as they were).
    Scenario ref = base;
    if (k.key == "safety.min_separation") {
      apply_override(s, "safety.enabled=true");
      apply_override(ref, "safety.enabled=true");
    }
    if (!v.empty()) {
      apply_override(s, k.key + "=" + v);
    } else {  // a number: the first of these that the key's bounds and the rules admit
      const double d = std::stod(k.default_value);
      for (double x : {d + 1, d * 0.5, d * 0.9, d * 1.1, 0.5}) {
        if (x == d) continue;
        Scenario t = ref;
        apply_override(t, k.key + "=" + (k.bounds.find("integer") != std::string::npos ? std::to_string(static_cast<long long>(x)) : std::to_string(x)));
        try {
          t.validate();
        } catch (const ScenarioError&) {
          continue;
        }
        s = t;
        break;
      }
    }
    REQUIRE_NOTHROW(s.validate());
    REQUIRE(s.origin.count(k.key) == 1);
    if (outside)
      CHECK(scenario_hash(s) == scenario_hash(ref));
    else
      CHECK(scenario_hash(s) != scenario_hash(ref));
  }
}

TEST_CASE("every key has a default, bounds and a meaning", "[scenario]") {
  for (const KeyInfo& k : scenario_keys()) {
    INFO(k.key);
    CHECK_FALSE(k.default_value.empty());
    CHECK_FALSE(k.bounds.empty());
    CHECK_FALSE(k.doc.empty());
  }
  CHECK_FALSE(scenario_rules().empty());
}

TEST_CASE("network.heartbeat_period defaults to 0.05 s per 10 agents within 0.05-0.5 s, and a value given is kept", "[scenario]") {
  CHECK(Scenario{}.network.heartbeat_period == 0);  // the key's default: resolved by load_scenario
  const std::pair<int, double> by_size[] = {{1, 0.05}, {3, 0.05}, {10, 0.05}, {30, 0.15}, {100, 0.5}, {118, 0.5}};
  for (const auto& [n, want] : by_size) {
    INFO(n << " agents");
    CHECK(load_scenario("", {"agents.count=" + std::to_string(n), "area.width=400", "area.height=400"})
              .network.heartbeat_period == Approx(want));
  }
  CHECK(load_scenario("", {"agents.count=100", "area.width=300", "area.height=300", "network.heartbeat_period=0.05"})
            .network.heartbeat_period == 0.05);
  CHECK(error_of("", {"network.heartbeat_period=0.0005"}) ==
        "--set network.heartbeat_period=0.0005: key 'network.heartbeat_period': value 0.0005 out of range (must be 0, the "
        "default for the fleet's size, or 0.001 .. 10)");
  CHECK_THAT(error_of("", {"network.heartbeat_period=11"}), Contains("out of range"));
}
