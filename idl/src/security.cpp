#include "uavcov/dds/security.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>

#include <ctime>
#include <filesystem>
#include <memory>
#include <regex>

#include "uavcov/dds/bus.h"
#include "uavcov/dds/convert.h"
#include "uavcov/fileio.h"

namespace uavcov::dds::security {
namespace fs = std::filesystem;

namespace {

template <typename T, void (*F)(T*)>
struct Deleter {
  void operator()(T* p) const { F(p); }
};
using Bio = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;
using Key = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Cert = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using Store = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX, X509_STORE_CTX_free>>;
using P7 = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;

constexpr std::size_t kMaxFile = 4u << 20;

std::string ssl_error() {
  const unsigned long e = ERR_get_error();
  ERR_clear_error();
  if (e == 0) return "OpenSSL gave no reason";
  char buf[256];
  ERR_error_string_n(e, buf, sizeof buf);
  return buf;
}

[[noreturn]] void fail(const std::string& file, const std::string& why) { throw SecurityError(file + ": " + why); }

std::string read(const std::string& path) {
  try {
    return read_file(path, "security file", kMaxFile);
  } catch (const std::exception& e) {
    throw SecurityError(std::string(e.what()) + " (make the files with: uavcov security init DIR --agents N)");
  }
}

Bio mem(const std::string& s) { return Bio(BIO_new_mem_buf(s.data(), static_cast<int>(s.size()))); }

std::string bio_text(BIO* b) {
  char* p = nullptr;
  const long n = BIO_get_mem_data(b, &p);
  return std::string(p, static_cast<std::size_t>(n));
}

Cert load_cert(const std::string& path) {
  const std::string text = read(path);
  Bio b = mem(text);
  Cert c(PEM_read_bio_X509(b.get(), nullptr, nullptr, nullptr));
  if (!c) fail(path, "not a PEM certificate (" + ssl_error() + ")");
  return c;
}

Key load_key(const std::string& path) {
  // A private key anyone on the host may read is anyone's identity: refused, as ssh does.
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && (st.st_mode & 077) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    fail(path, std::string("readable by others (mode ") + mode + "): a private key must be its owner's alone (chmod 600 " +
                   path + ")");
  }
  const std::string text = read(path);
  Bio b = mem(text);
  Key k(PEM_read_bio_PrivateKey(b.get(), nullptr, nullptr, nullptr));
  if (!k) fail(path, "not an unencrypted PEM private key (" + ssl_error() + ")");
  return k;
}

// The subject as Fast DDS compares it with a grant's <subject_name> (RFC 2253 order).
std::string subject_of(X509* c) {
  Bio b(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(b.get(), X509_get_subject_name(c), 0, XN_FLAG_RFC2253);
  return bio_text(b.get());
}

// The signed text of an S/MIME file, verified against the CA as Fast DDS does (PKCS7_TEXT).
std::string verified_content(const std::string& path, X509* ca) {
  const std::string text = read(path);
  Bio in = mem(text);
  BIO* data = nullptr;
  P7 p7(SMIME_read_PKCS7(in.get(), &data));
  Bio data_owner(data);
  if (!p7) fail(path, "not an S/MIME signed file (" + ssl_error() + ")");
  Store store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca);
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), data, out.get(), PKCS7_TEXT) != 1)
    fail(path, "its signature does not verify with the fleet's CA (edited after signing, or signed by another CA): " +
                   ssl_error());
  return bio_text(out.get());
}

std::string tag(const std::string& xml, const std::string& name) {
  const auto a = xml.find("<" + name + ">");
  const auto b = xml.find("</" + name + ">");
  if (a == std::string::npos || b == std::string::npos || b < a) return {};
  const auto s = a + name.size() + 2;
  std::string v = xml.substr(s, b - s);
  const auto f = v.find_first_not_of(" \t\r\n"), l = v.find_last_not_of(" \t\r\n");
  return f == std::string::npos ? std::string() : v.substr(f, l - f + 1);
}

// Whether the <domains> of an XML allow `domain` (ids and id ranges; -1: nothing to check).
bool allows_domain(const std::string& xml, int domain) {
  if (domain < 0) return true;
  static const std::regex id(R"(<id>\s*(\d+)\s*</id>)");
  static const std::regex range(R"(<id_range>\s*<min>\s*(\d+)\s*</min>\s*<max>\s*(\d+)\s*</max>\s*</id_range>)");
  for (std::sregex_iterator it(xml.begin(), xml.end(), id), end; it != end; ++it)
    if (std::stol((*it)[1]) == domain) return true;
  for (std::sregex_iterator it(xml.begin(), xml.end(), range), end; it != end; ++it)
    if (std::stol((*it)[1]) <= domain && domain <= std::stol((*it)[2])) return true;
  return false;
}

// Fast DDS reads the dates of a grant as local time (std::get_time, then mktime).
bool parse_local(const std::string& s, std::time_t& t) {
  std::tm tm{};
  if (!strptime(s.c_str(), "%Y-%m-%dT%H:%M:%S", &tm)) return false;
  tm.tm_isdst = -1;
  t = std::mktime(&tm);
  return t != static_cast<std::time_t>(-1);
}

std::string utc(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

// ---------------------------------------------------------------- making the files

Key new_key() {
  Key k(EVP_EC_gen("P-256"));
  if (!k) throw SecurityError("cannot make an EC P-256 key: " + ssl_error());
  return k;
}

void add_ext(X509* c, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, c, nullptr, nullptr, 0);
  X509_EXTENSION* e = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
  if (!e) throw SecurityError(std::string("cannot make the extension ") + value + ": " + ssl_error());
  X509_add_ext(c, e, -1);
  X509_EXTENSION_free(e);
}

Cert new_cert(const std::string& cn, EVP_PKEY* key, X509* issuer, EVP_PKEY* issuer_key, long days, bool ca) {
  Cert c(X509_new());
  X509_set_version(c.get(), 2);
  unsigned char serial[8];
  RAND_bytes(serial, sizeof serial);
  serial[0] &= 0x7f;
  BIGNUM* bn = BN_bin2bn(serial, sizeof serial, nullptr);
  BN_to_ASN1_INTEGER(bn, X509_get_serialNumber(c.get()));
  BN_free(bn);
  // Valid from an hour ago: hosts whose clocks differ a little still accept each other.
  X509_gmtime_adj(X509_getm_notBefore(c.get()), -3600);
  X509_gmtime_adj(X509_getm_notAfter(c.get()), days * 86400L);
  X509_NAME* name = X509_get_subject_name(c.get());
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC, reinterpret_cast<const unsigned char*>(cn.c_str()), -1, -1, 0);
  X509_set_issuer_name(c.get(), issuer ? X509_get_subject_name(issuer) : name);
  X509_set_pubkey(c.get(), key);
  X509* iss = issuer ? issuer : c.get();
  add_ext(c.get(), iss, NID_basic_constraints, ca ? "critical,CA:TRUE" : "critical,CA:FALSE");
  add_ext(c.get(), iss, NID_key_usage, ca ? "critical,keyCertSign,cRLSign,digitalSignature" : "critical,digitalSignature,keyAgreement");
  if (X509_sign(c.get(), issuer_key, EVP_sha256()) == 0) throw SecurityError("cannot sign the certificate of " + cn + ": " + ssl_error());
  return c;
}

std::string pem(X509* c) {
  Bio b(BIO_new(BIO_s_mem()));
  PEM_write_bio_X509(b.get(), c);
  return bio_text(b.get());
}

std::string pem(EVP_PKEY* k) {
  Bio b(BIO_new(BIO_s_mem()));
  PEM_write_bio_PrivateKey(b.get(), k, nullptr, nullptr, 0, nullptr, nullptr);  // PKCS#8, unencrypted
  return bio_text(b.get());
}

// What `openssl smime -sign -text` writes: clear-signed S/MIME (Fast DDS verifies it with
// PKCS7_TEXT, so the text header is required).
std::string smime_sign(const std::string& text, X509* ca, EVP_PKEY* ca_key) {
  const int flags = PKCS7_DETACHED | PKCS7_TEXT | PKCS7_STREAM;
  Bio in = mem(text);
  P7 p7(PKCS7_sign(ca, ca_key, nullptr, in.get(), flags));
  if (!p7) throw SecurityError("cannot sign: " + ssl_error());
  Bio out(BIO_new(BIO_s_mem()));
  if (SMIME_write_PKCS7(out.get(), p7.get(), in.get(), flags) != 1) throw SecurityError("cannot write S/MIME: " + ssl_error());
  return bio_text(out.get());
}

std::string domains_xml(int domain) {
  return domain < 0 ? "<domains><id_range><min>0</min><max>232</max></id_range></domains>"
                    : "<domains><id>" + std::to_string(domain) + "</id></domains>";
}

std::string governance_xml(int domain, Protection p) {
  // Authentication and read and write access control always; the protection kinds by level.
  const char* rtps = p == Protection::Sign ? "SIGN" : "NONE";
  const char* enc = p == Protection::Encrypt ? "ENCRYPT" : "NONE";
  const char* on = p == Protection::Encrypt ? "true" : "false";
  return R"(<?xml version="1.0" encoding="utf-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      )" + domains_xml(domain) +
         R"(
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>)" + enc + R"(</discovery_protection_kind>
      <liveliness_protection_kind>)" + enc + R"(</liveliness_protection_kind>
      <rtps_protection_kind>)" + rtps + R"(</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>)" + on + R"(</enable_discovery_protection>
          <enable_liveliness_protection>)" + on + R"(</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>)" + enc + R"(</metadata_protection_kind>
          <data_protection_kind>)" + enc + R"(</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
}

std::string topics_xml(const std::vector<std::string>& topics) {
  std::string s;
  for (const auto& t : topics) s += "            <topic>" + t + "</topic>\n";
  return s;
}

std::string permissions_xml(const std::string& identity, const std::string& subject, const Grant& g, int domain,
                            std::time_t from, std::time_t to) {
  std::string s = R"(<?xml version="1.0" encoding="utf-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name=")" + identity + R"(">
      <subject_name>)" + subject + R"(</subject_name>
      <validity>
        <not_before>)" + utc(from) + R"(</not_before>
        <not_after>)" + utc(to) + R"(</not_after>
      </validity>
      <allow_rule>
        )" + domains_xml(domain) + "\n";
  if (!g.publish.empty()) s += "        <publish>\n          <topics>\n" + topics_xml(g.publish) + "          </topics>\n        </publish>\n";
  if (!g.subscribe.empty())
    s += "        <subscribe>\n          <topics>\n" + topics_xml(g.subscribe) + "          </topics>\n        </subscribe>\n";
  s += R"(      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)";
  return s;
}

void write_private(const std::string& path, const std::string& data) { write_file_atomic(path, data, 0600); }

}  // namespace

std::string agent_identity(int agent) { return "agent-" + std::to_string(agent); }

const char* protection_name(Protection p) {
  return p == Protection::Sign ? "sign" : p == Protection::Encrypt ? "encrypt" : "none";
}

Protection parse_protection(const std::string& name) {
  if (name == "none") return Protection::None;
  if (name == "sign") return Protection::Sign;
  if (name == "encrypt") return Protection::Encrypt;
  throw SecurityError("protection '" + name + "' (allowed: none, sign, encrypt)");
}

Grant grant_for(const std::string& identity, int agents) {
  // A discovery server relays discovery only: no topic of its own.
  if (identity == kDiscoveryServerIdentity) return {};
  // The table's party of the identity (topics.h): its grants are what the table lets it
  // write and read, topic by topic, in a fleet of `agents`.
  Party party = Party::Observer;
  int id = -1;
  if (!party_of(identity, party, id) || (party == Party::Agents && id >= agents))
    throw SecurityError("no identity '" + identity + "' in a fleet of " + std::to_string(agents) + " agents");
  Grant g;
  for (const TopicSpec& t : topic_table()) {
    // The bench's own topics exist only for the bench's identities.
    if (!t.fleet && party != Party::BenchPing && party != Party::BenchPong) continue;
    for (int index : t.indices(agents)) {
      if (t.writes(party, id, index)) g.publish.push_back(t.name(index));
      if (t.reads(party, id, index)) g.subscribe.push_back(t.name(index));
    }
  }
  return g;
}

Files files_of(const std::string& dir, const std::string& identity) {
  std::error_code ec;
  const fs::path d = fs::absolute(dir, ec);
  Files f;
  f.ca = (d / "ca.pem").string();
  f.certificate = (d / (identity + ".pem")).string();
  f.key = (d / (identity + ".key")).string();
  f.governance = (d / "governance.p7s").string();
  f.permissions = (d / ("permissions-" + identity + ".p7s")).string();
  return f;
}

std::vector<std::string> init(const std::string& dir, const InitOptions& o) {
  if (o.agents < 1) throw SecurityError("--agents: at least 1");
  if (o.days < 1 || o.days > 36500) throw SecurityError("--days: 1 to 36500");
  if (o.domain > 232) throw SecurityError("--domain: 0 to 232");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw SecurityError(dir + ": cannot make the folder: " + ec.message());
  ::chmod(dir.c_str(), 0700);
  std::vector<std::string> written;
  const fs::path d(dir);
  // The CA: reused, so that identities already handed out stay valid when the fleet grows.
  Key ca_key;
  Cert ca;
  if (fs::exists(d / "ca.pem") && fs::exists(d / "ca.key")) {
    ca = load_cert((d / "ca.pem").string());
    ca_key = load_key((d / "ca.key").string());
    if (X509_check_private_key(ca.get(), ca_key.get()) != 1)
      fail((d / "ca.key").string(), "is not the key of ca.pem");
  } else {
    ca_key = new_key();
    ca = new_cert("uavcov-ca", ca_key.get(), nullptr, ca_key.get(), 10L * o.days, true);
    write_private((d / "ca.key").string(), pem(ca_key.get()));
    write_file_atomic((d / "ca.pem").string(), pem(ca.get()));
    written.insert(written.end(), {"ca.key", "ca.pem"});
  }
  const std::string gov = governance_xml(o.domain, o.protection);
  write_file_atomic((d / "governance.xml").string(), gov);
  write_file_atomic((d / "governance.p7s").string(), smime_sign(gov, ca.get(), ca_key.get()));
  written.insert(written.end(), {"governance.xml", "governance.p7s"});
  std::vector<std::string> names = {"world", "coordinator", "observer", kDiscoveryServerIdentity, "bench-ping", "bench-pong"};
  for (int i = 0; i < o.agents; ++i) names.push_back(agent_identity(i));
  const std::time_t now = std::time(nullptr);
  // Fast DDS reads these dates as local time: written in UTC, from a day back.
  const std::time_t from = now - 86400, to = now + static_cast<std::time_t>(o.days) * 86400;
  for (const std::string& n : names) {
    Key k = new_key();
    Cert c = new_cert(n, k.get(), ca.get(), ca_key.get(), o.days, false);
    write_private((d / (n + ".key")).string(), pem(k.get()));
    write_file_atomic((d / (n + ".pem")).string(), pem(c.get()));
    const std::string xml = permissions_xml(n, subject_of(c.get()), grant_for(n, o.agents), o.domain, from, to);
    write_file_atomic((d / ("permissions-" + n + ".xml")).string(), xml);
    write_file_atomic((d / ("permissions-" + n + ".p7s")).string(), smime_sign(xml, ca.get(), ca_key.get()));
    written.insert(written.end(), {n + ".key", n + ".pem", "permissions-" + n + ".xml", "permissions-" + n + ".p7s"});
  }
  // The discovery server's profile (fast-discovery-server -x FILE): its identity's files.
  {
    const Files f = files_of(dir, kDiscoveryServerIdentity);
    auto prop = [](const std::string& name, const std::string& value) {
      return "            <property><name>" + name + "</name><value>" + value + "</value></property>\n";
    };
    const std::string xml =
        "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n"
        "<!-- uavcov security init: fast-discovery-server -i 0 -l IP -p PORT -x this file (docs/security.md) -->\n"
        "<dds xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\">\n"
        "  <profiles>\n"
        "    <!-- UDPv4 only: no shared-memory files to leave behind, none of the clients' held open -->\n"
        "    <transport_descriptors>\n"
        "      <transport_descriptor>\n"
        "        <transport_id>uavcov_udp</transport_id>\n"
        "        <type>UDPv4</type>\n"
        "      </transport_descriptor>\n"
        "    </transport_descriptors>\n"
        "    <participant profile_name=\"uavcov_discovery_server\" is_default_profile=\"true\">\n"
        "      <rtps>\n"
        "        <userTransports>\n"
        "          <transport_id>uavcov_udp</transport_id>\n"
        "        </userTransports>\n"
        "        <useBuiltinTransports>false</useBuiltinTransports>\n"
        "        <prefix>44.53.00.5f.45.50.52.4f.53.49.4d.41</prefix>\n"
        "        <builtin>\n"
        "          <discovery_config>\n"
        "            <discoveryProtocol>SERVER</discoveryProtocol>\n"
        "          </discovery_config>\n"
        "        </builtin>\n"
        "        <propertiesPolicy>\n"
        "          <properties>\n" +
        prop("dds.sec.auth.plugin", "builtin.PKI-DH") +
        prop("dds.sec.auth.builtin.PKI-DH.identity_ca", "file://" + f.ca) +
        prop("dds.sec.auth.builtin.PKI-DH.identity_certificate", "file://" + f.certificate) +
        prop("dds.sec.auth.builtin.PKI-DH.private_key", "file://" + f.key) +
        prop("dds.sec.access.plugin", "builtin.Access-Permissions") +
        prop("dds.sec.access.builtin.Access-Permissions.permissions_ca", "file://" + f.ca) +
        prop("dds.sec.access.builtin.Access-Permissions.governance", "file://" + f.governance) +
        prop("dds.sec.access.builtin.Access-Permissions.permissions", "file://" + f.permissions) +
        prop("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC") +
        "          </properties>\n"
        "        </propertiesPolicy>\n"
        "      </rtps>\n"
        "    </participant>\n"
        "  </profiles>\n"
        "</dds>\n";
    write_file_atomic((d / kDiscoveryServerProfile).string(), xml);
    written.push_back(kDiscoveryServerProfile);
  }
  sync_folder(dir);
  return written;
}

Files check(const std::string& dir, const std::string& identity, int domain) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw SecurityError("security.dir: '" + dir + "' is not a folder (make it with: uavcov security init " + dir + " --agents N)");
  const Files f = files_of(dir, identity);
  Cert ca = load_cert(f.ca);
  Cert c = load_cert(f.certificate);
  Key k = load_key(f.key);
  if (X509_check_private_key(c.get(), k.get()) != 1) fail(f.key, "is not the key of " + f.certificate);
  {
    Store store(X509_STORE_new());
    X509_STORE_add_cert(store.get(), ca.get());
    StoreCtx ctx(X509_STORE_CTX_new());
    X509_STORE_CTX_init(ctx.get(), store.get(), c.get(), nullptr);
    if (X509_verify_cert(ctx.get()) != 1)
      fail(f.certificate, std::string("not accepted by ") + f.ca + ": " +
                              X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get())));
  }
  const std::string gov = verified_content(f.governance, ca.get());
  if (!allows_domain(gov, domain)) fail(f.governance, "does not cover DDS domain " + std::to_string(domain));
  Files out = f;
  out.protection = tag(gov, "data_protection_kind") == "ENCRYPT" ? Protection::Encrypt
                   : tag(gov, "rtps_protection_kind") == "SIGN"  ? Protection::Sign
                                                                 : Protection::None;
  const std::string perm = verified_content(f.permissions, ca.get());
  const std::string subject = subject_of(c.get());
  if (tag(perm, "subject_name") != subject)
    fail(f.permissions, "grants '" + tag(perm, "subject_name") + "', not this certificate's subject '" + subject + "'");
  std::time_t from = 0, to = 0;
  if (!parse_local(tag(perm, "not_before"), from) || !parse_local(tag(perm, "not_after"), to))
    fail(f.permissions, "its <validity> dates are not YYYY-MM-DDTHH:MM:SS");
  const std::time_t now = std::time(nullptr);
  if (now < from) fail(f.permissions, "not valid before " + tag(perm, "not_before"));
  if (now > to) fail(f.permissions, "expired on " + tag(perm, "not_after") + " (make new ones with uavcov security init)");
  if (!allows_domain(perm, domain)) fail(f.permissions, "does not allow DDS domain " + std::to_string(domain));
  return out;
}

}  // namespace uavcov::dds::security
