// The security files: what `uavcov security init` makes, and every file Fast DDS would
// refuse without saying why is refused by check() with the file and the reason.
#include <catch2/catch.hpp>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <tuple>
#include <vector>

#include "helpers.h"
#include "uavcov/dds/security.h"
#include "uavcov/dds/topics.h"

using namespace uavcov::dds::security;
namespace fs = std::filesystem;

namespace {
struct Dir {
  explicit Dir(const std::string& tag, int agents = 3, int domain = -1)
      : path("/tmp/uavcov-test-sec-" + tag + "-" + std::to_string(::getpid())) {
    fs::remove_all(path);
    InitOptions o;
    o.agents = agents;
    o.domain = domain;
    init(path, o);
  }
  ~Dir() { fs::remove_all(path); }
  std::string operator/(const std::string& f) const { return path + "/" + f; }
  std::string path;
};
std::string slurp(const std::string& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
void put(const std::string& p, const std::string& s) { std::ofstream(p) << s; }
}  // namespace

TEST_CASE("security init makes one identity per process, granted exactly its own topics", "[security]") {
  const Dir d("init");
  for (const char* id : {"world", "coordinator", "agent-0", "agent-1", "agent-2", "bench-ping", "bench-pong"}) {
    INFO(id);
    CHECK_NOTHROW(check(d.path, id, 0));
    CHECK_NOTHROW(check(d.path, id, 232));
  }
  CHECK((fs::status(d / "ca.key").permissions() & fs::perms::others_read) == fs::perms::none);
  CHECK((fs::status(d / "agent-0.key").permissions() & fs::perms::group_read) == fs::perms::none);
  const std::string p1 = slurp(d / "permissions-agent-1.xml");
  CHECK(p1.find("<subject_name>CN=agent-1</subject_name>") != std::string::npos);
  CHECK(p1.find("<topic>uavcov_gamma_decision_1</topic>") != std::string::npos);
  CHECK(p1.find("<topic>uavcov_gamma_decision_0</topic>") == std::string::npos);
  CHECK(p1.find("<topic>uavcov_join_1</topic>") != std::string::npos);
  CHECK(p1.find("uavcov_episode_control</topic>") != std::string::npos);  // read only:
  const Grant g = grant_for("agent-1", 3);
  CHECK(std::find(g.publish.begin(), g.publish.end(), "uavcov_episode_control") == g.publish.end());
  CHECK(std::find(g.subscribe.begin(), g.subscribe.end(), "uavcov_episode_control") != g.subscribe.end());
  CHECK_THROWS_WITH(grant_for("agent-3", 3), "no identity 'agent-3' in a fleet of 3 agents");
  // The observer (a recorder, a viewer) reads every fleet topic but the requests and answers
  // (the world relays them in its states) and writes none; the discovery server has no
  // topic; both have their files, and the server its profile.
  const Grant obs = grant_for("observer", 3);
  CHECK(obs.publish.empty());
  std::size_t fleet_topics = 0;
  for (const auto& t : uavcov::dds::topic_table())
    if (t.fleet && t.id != uavcov::dds::TopicId::Request && t.id != uavcov::dds::TopicId::Decision)
      fleet_topics += t.indices(3).size();
  CHECK(obs.subscribe.size() == fleet_topics);
  CHECK(std::find(obs.subscribe.begin(), obs.subscribe.end(), "uavcov_world_state") != obs.subscribe.end());
  CHECK(std::find(obs.subscribe.begin(), obs.subscribe.end(), "uavcov_decision_request_0") == obs.subscribe.end());
  CHECK(grant_for(kDiscoveryServerIdentity, 3).publish.empty());
  CHECK(grant_for(kDiscoveryServerIdentity, 3).subscribe.empty());
  CHECK_NOTHROW(check(d.path, "observer", 0));
  CHECK_NOTHROW(check(d.path, kDiscoveryServerIdentity, 0));
  const std::string profile = slurp(d / kDiscoveryServerProfile);
  CHECK(profile.find("<discoveryProtocol>SERVER</discoveryProtocol>") != std::string::npos);
  CHECK(profile.find("file://" + fs::absolute(d / "discovery-server.key").string()) != std::string::npos);
  // The default level: authentication and access control, no signing, no encryption.
  CHECK(check(d.path, "world", 0).protection == Protection::None);
  // A second init keeps the CA: identities made before stay valid.
  const std::string ca = slurp(d / "ca.pem");
  InitOptions o;
  o.agents = 5;
  init(d.path, o);
  CHECK(slurp(d / "ca.pem") == ca);
  CHECK_NOTHROW(check(d.path, "agent-4", 3));
}

TEST_CASE("security init writes the level asked for into the governance, and check reads it back", "[security]") {
  for (const auto& [p, rtps, data] : std::vector<std::tuple<Protection, std::string, std::string>>{
           {Protection::None, "NONE", "NONE"}, {Protection::Sign, "SIGN", "NONE"}, {Protection::Encrypt, "NONE", "ENCRYPT"}}) {
    INFO(protection_name(p));
    const Dir d(std::string("level-") + protection_name(p));
    InitOptions o;
    o.agents = 2;
    o.protection = p;
    init(d.path, o);
    const std::string gov = slurp(d / "governance.xml");
    CHECK(gov.find("<rtps_protection_kind>" + rtps + "</rtps_protection_kind>") != std::string::npos);
    CHECK(gov.find("<data_protection_kind>" + data + "</data_protection_kind>") != std::string::npos);
    CHECK(gov.find("<allow_unauthenticated_participants>false</allow_unauthenticated_participants>") != std::string::npos);
    CHECK(gov.find("<enable_join_access_control>true</enable_join_access_control>") != std::string::npos);
    CHECK(gov.find("<enable_read_access_control>true</enable_read_access_control>") != std::string::npos);
    CHECK(gov.find("<enable_write_access_control>true</enable_write_access_control>") != std::string::npos);
    CHECK(check(d.path, "agent-1", 0).protection == p);
    CHECK(parse_protection(protection_name(p)) == p);
  }
  CHECK_THROWS_WITH(parse_protection("rot13"), "protection 'rot13' (allowed: none, sign, encrypt)");
}

TEST_CASE("security files Fast DDS would refuse without a reason are refused naming the file and why", "[security]") {
  const Dir d("bad");
  using Catch::Matchers::Contains;
  CHECK_THROWS_WITH(check("/nonexistent/sec", "world", 0), Contains("'/nonexistent/sec' is not a folder"));
  CHECK_THROWS_WITH(check(d.path, "agent-7", 0), Contains("agent-7.pem") && Contains("uavcov security init"));
  SECTION("permissions edited after signing") {
    std::string p = slurp(d / "permissions-agent-0.p7s");
    const auto at = p.find("uavcov_gamma_decision_0");
    REQUIRE(at != std::string::npos);
    p.replace(at, 23, "uavcov_gamma_decision_*");
    put(d / "permissions-agent-0.p7s", p);
    CHECK_THROWS_WITH(check(d.path, "agent-0", 0),
                      Contains("permissions-agent-0.p7s: its signature does not verify with the fleet's CA"));
  }
  SECTION("another identity's permissions") {
    fs::copy_file(d / "permissions-agent-1.p7s", d / "permissions-agent-2.p7s", fs::copy_options::overwrite_existing);
    CHECK_THROWS_WITH(check(d.path, "agent-2", 0), Contains("permissions-agent-2.p7s: grants 'CN=agent-1'") &&
                                                       Contains("not this certificate's subject 'CN=agent-2'"));
  }
  SECTION("a certificate of another CA") {
    const Dir other("other");
    fs::copy_file(other / "agent-0.pem", d / "agent-0.pem", fs::copy_options::overwrite_existing);
    fs::copy_file(other / "agent-0.key", d / "agent-0.key", fs::copy_options::overwrite_existing);
    CHECK_THROWS_WITH(check(d.path, "agent-0", 0), Contains("agent-0.pem: not accepted by") &&
                                                       Contains("certificate signature failure"));  // both CAs are CN=uavcov-ca
  }
  SECTION("a private key others may read") {
    // issue 22: a key readable by everyone (0644) was accepted without a word.
    ::chmod((d / "agent-0.key").c_str(), 0644);
    CHECK_THROWS_WITH(check(d.path, "agent-0", 0), Contains("agent-0.key: readable by others (mode 0644)") &&
                                                       Contains("chmod 600"));
    ::chmod((d / "agent-0.key").c_str(), 0640);
    CHECK_THROWS_WITH(check(d.path, "agent-0", 0), Contains("agent-0.key: readable by others (mode 0640)"));
    ::chmod((d / "agent-0.key").c_str(), 0600);
    CHECK_NOTHROW(check(d.path, "agent-0", 0));
  }
  SECTION("a key that is not the certificate's") {
    fs::copy_file(d / "agent-1.key", d / "agent-0.key", fs::copy_options::overwrite_existing);
    CHECK_THROWS_WITH(check(d.path, "agent-0", 0), Contains("agent-0.key: is not the key of"));
  }
  SECTION("a governance signed by someone else") {
    const Dir other("othergov");
    fs::copy_file(other / "governance.p7s", d / "governance.p7s", fs::copy_options::overwrite_existing);
    CHECK_THROWS_WITH(check(d.path, "world", 0), Contains("governance.p7s: its signature does not verify"));
  }
  SECTION("expired permissions, re-signed by the fleet's CA") {
    std::string x = slurp(d / "permissions-world.xml");
    const auto a = x.find("<not_after>") + 11;
    x.replace(a, 19, "2020-02-01T00:00:00");
    put(d / "w.xml", x);
    const uavcov::test::Shell o = uavcov::test::shell("openssl smime -sign -text -in " + (d / "w.xml") + " -out " +
                                                      (d / "permissions-world.p7s") + " -signer " + (d / "ca.pem") +
                                                      " -inkey " + (d / "ca.key") + " 2>&1");
    REQUIRE(o.status == 0);
    CHECK_THROWS_WITH(check(d.path, "world", 0), Contains("permissions-world.p7s: expired on 2020-02-01T00:00:00"));
  }
}

TEST_CASE("security files made for one domain are refused on another", "[security]") {
  const Dir d("domain", 3, 7);
  CHECK_NOTHROW(check(d.path, "agent-0", 7));
  CHECK_THROWS_WITH(check(d.path, "agent-0", 8), Catch::Matchers::Contains("governance.p7s: does not cover DDS domain 8"));
}
