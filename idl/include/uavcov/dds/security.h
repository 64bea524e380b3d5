// DDS Security for a fleet (docs/security.md): every process authenticates with a
// certificate of the fleet's own CA, and the permissions signed by that CA let each identity
// write only its own topics. The files live in one folder, made by `uavcov security init`;
// `security.enabled` switches it on and `security.dir` names the folder.
#pragma once
#include <stdexcept>
#include <string>
#include <vector>

namespace uavcov::dds::security {

// Wrong, missing or expired security files: the message names the file and what is wrong.
class SecurityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The identity (certificate subject CN) of each role: "world", "coordinator", "agent-<i>";
// "observer" (a recorder, a viewer: it may read every fleet topic and write none); the DDS
// benchmark uses "bench-ping" and "bench-pong".
std::string agent_identity(int agent);
// A Fast DDS discovery server of a secured fleet authenticates too: its identity (no topic
// granted) and its profile in the folder, for fast-discovery-server -x.
inline constexpr const char* kDiscoveryServerIdentity = "discovery-server";
inline constexpr const char* kDiscoveryServerProfile = "discovery-server.xml";

// The topics an identity may publish and subscribe to in a fleet of `agents` UAVs: exactly
// the ones its role's process creates.
struct Grant {
  std::vector<std::string> publish, subscribe;
};
Grant grant_for(const std::string& identity, int agents);

// What the governance protects beyond authentication and access control (docs/security.md):
//   None:    nothing more: a participant without the fleet's certificates reads and writes
//            nothing, but the payloads cross the wire in clear and raw packets can be forged;
//   Sign:    every RTPS message is authenticated (no forged packets);
//   Encrypt: AES-GCM on discovery, liveliness, metadata and data (no sniffing either).
enum class Protection { None, Sign, Encrypt };
const char* protection_name(Protection p);  // "none", "sign", "encrypt"
Protection parse_protection(const std::string& name);  // throws SecurityError

struct InitOptions {
  int agents = 3;
  int days = 365;    // validity of the identities and permissions
  int domain = -1;   // the one DDS domain allowed; -1: any (0..232)
  Protection protection = Protection::None;
};
// Writes into `dir` a CA (reused when `dir` already holds ca.pem and ca.key), a key and
// certificate per identity, the governance and each identity's permissions, signed.
// Returns the files written, relative to `dir`.
std::vector<std::string> init(const std::string& dir, const InitOptions& o);

// The files of `identity`, by absolute path.
struct Files {
  std::string ca, certificate, key, governance, permissions;
  Protection protection = Protection::None;  // what the governance says
};
Files files_of(const std::string& dir, const std::string& identity);

// Checks what Fast DDS would refuse without saying why: every file present and signed by
// the CA, the certificate valid now and matching the key, the permissions granted to its
// subject, valid now and allowing `domain`. Throws SecurityError naming the file.
Files check(const std::string& dir, const std::string& identity, int domain);

}  // namespace uavcov::dds::security
