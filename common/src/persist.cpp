#include "uavcov/persist.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "uavcov/fileio.h"

namespace uavcov {
namespace {

constexpr char kMagic[8] = {'U', 'A', 'V', 'C', 'O', 'V', 'Q', '\0'};
constexpr std::uint16_t kActionBits = 0x3FE;  // actions 1..9
constexpr std::size_t kHeaderBytes = 8 + 6 * 4 + 3 * 8 + 4 * 8 + 8;

std::size_t entry_bytes(int key_words) { return 8u * static_cast<std::size_t>(key_words) + 9 * 8 + 9 * 4 + 9 * 2 + 2 + 2; }

std::uint64_t fnv1a(const char* p, std::size_t n) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(p[i]);
    h *= 0x100000001b3ULL;
  }
  return h;
}

class Writer {
 public:
  template <typename T>
  void put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));  // little-endian hosts only (x86-64, arm64)
    buf.append(b, sizeof(T));
  }
  std::string buf;
};

class Reader {
 public:
  Reader(const std::string& b, const std::string& path) : b_(b), path_(path) {}
  template <typename T>
  T get() {
    if (pos_ + sizeof(T) > b_.size()) throw QTableFileError(path_ + ": truncated Q-table file");
    T v;
    std::memcpy(&v, &b_[pos_], sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::size_t pos() const { return pos_; }

 private:
  const std::string& b_;
  const std::string& path_;
  std::size_t pos_ = 0;
};

}  // namespace

void save_qtable(const std::string& path, const QTable& t, const QTableHeader& h) {
  Writer w;
  w.buf.append(kMagic, 8);
  w.put<std::uint32_t>(kQTableVersion);
  w.put<std::uint32_t>(h.algorithm == Algorithm::Mcq ? 0 : 1);
  w.put<std::uint32_t>(h.agent);
  w.put<std::uint32_t>(h.agents);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(t.key_words()));
  w.put<std::uint32_t>(0);
  w.put<std::uint64_t>(h.scenario_hash);
  w.put<std::uint64_t>(h.episodes);
  w.put<std::uint64_t>(h.training_ticks);
  for (auto r : h.rng) w.put<std::uint64_t>(r);
  w.put<std::uint64_t>(t.size());
  w.buf.reserve(w.buf.size() + t.size() * entry_bytes(t.key_words()) + 8);
  for (std::int32_t i = 0; i < static_cast<std::int32_t>(t.size()); ++i) {
    const std::uint64_t* k = t.key(i);
    for (int j = 0; j < t.key_words(); ++j) w.put<std::uint64_t>(k[j]);
    const QRow& r = t.row(i);
    for (double q : r.q) w.put<double>(q);
    for (std::int32_t n : r.next) w.put<std::int32_t>(n);
    for (std::uint16_t a : r.next_allowed) w.put<std::uint16_t>(a);
    w.put<std::uint16_t>(r.allowed);
    w.put<std::uint16_t>(r.experienced);
  }
  w.put<std::uint64_t>(fnv1a(w.buf.data(), w.buf.size()));

  try {
    write_file_atomic(path, w.buf);
  } catch (const std::runtime_error& e) {
    throw QTableFileError(e.what());
  }
}

QTable load_qtable(const std::string& path, const QTableHeader& expect, int key_words, QTableHeader* got) {
  std::string b;
  try {
    b = read_file(path, "Q-table file", kMaxQTableBytes);
  } catch (const FileReadError& e) {
    throw QTableFileError(e.what());
  }
  if (b.size() < kHeaderBytes + 8) throw QTableFileError(path + ": truncated Q-table file (" + std::to_string(b.size()) + " bytes)");
  if (std::memcmp(b.data(), kMagic, 8) != 0) throw QTableFileError(path + ": not a uavcov Q-table file");
  std::uint64_t stored;
  std::memcpy(&stored, &b[b.size() - 8], 8);
  Reader r(b, path);
  r.get<std::uint64_t>();  // magic
  QTableHeader h;
  h.version = r.get<std::uint32_t>();
  if (h.version != kQTableVersion)
    throw QTableFileError(path + ": Q-table format version " + std::to_string(h.version) + ", this build reads " +
                          std::to_string(kQTableVersion));
  const std::uint32_t algo = r.get<std::uint32_t>();
  h.algorithm = algo == 0 ? Algorithm::Mcq : Algorithm::Miq;
  h.agent = r.get<std::uint32_t>();
  h.agents = r.get<std::uint32_t>();
  const std::uint32_t kw = r.get<std::uint32_t>();
  r.get<std::uint32_t>();
  h.scenario_hash = r.get<std::uint64_t>();
  h.episodes = r.get<std::uint64_t>();
  h.training_ticks = r.get<std::uint64_t>();
  for (auto& x : h.rng) x = r.get<std::uint64_t>();
  const std::uint64_t entries = r.get<std::uint64_t>();
  if (kw == 0 || kw > 4096 || entries > b.size() / entry_bytes(static_cast<int>(kw)))
    throw QTableFileError(path + ": corrupt Q-table file (" + std::to_string(entries) + " entries of " +
                          std::to_string(kw) + " key words cannot fit in " + std::to_string(b.size()) + " bytes)");
  const std::size_t want = kHeaderBytes + entries * entry_bytes(static_cast<int>(kw)) + 8;
  if (b.size() < want) throw QTableFileError(path + ": truncated Q-table file (" + std::to_string(b.size()) + " of " + std::to_string(want) + " bytes)");
  if (b.size() > want) throw QTableFileError(path + ": corrupt Q-table file (trailing bytes)");
  if (fnv1a(b.data(), b.size() - 8) != stored) throw QTableFileError(path + ": corrupt Q-table file (checksum mismatch)");
  if (algo > 1) throw QTableFileError(path + ": corrupt Q-table file (algorithm " + std::to_string(algo) + ")");
  if (h.algorithm == Algorithm::Miq && h.rng == std::array<std::uint64_t, 4>{})
    throw QTableFileError(path + ": corrupt Q-table file (MI-Q generator state is all zero)");
  auto mismatch = [&](const std::string& what, const std::string& file, const std::string& wanted) {
    throw QTableFileError(path + ": Q-table is for " + what + " " + file + ", expected " + wanted);
  };
  if (h.algorithm != expect.algorithm) mismatch("algorithm", algorithm_name(h.algorithm), algorithm_name(expect.algorithm));
  if (h.agent != expect.agent) mismatch("agent", std::to_string(h.agent), std::to_string(expect.agent));
  if (h.agents != expect.agents) mismatch("agent count", std::to_string(h.agents), std::to_string(expect.agents));
  if (static_cast<int>(kw) != key_words) mismatch("state keys of words", std::to_string(kw), std::to_string(key_words));
  if (h.scenario_hash != expect.scenario_hash) {
    char a[20], e[20];
    std::snprintf(a, sizeof a, "%016llx", static_cast<unsigned long long>(h.scenario_hash));
    std::snprintf(e, sizeof e, "%016llx", static_cast<unsigned long long>(expect.scenario_hash));
    mismatch("scenario", a, e);
  }
  QTable t(key_words);
  std::vector<std::uint64_t> key(static_cast<std::size_t>(key_words));
  for (std::uint64_t i = 0; i < entries; ++i) {
    for (auto& k : key) k = r.get<std::uint64_t>();
    const std::int32_t id = t.insert(key.data());
    if (id != static_cast<std::int32_t>(i)) throw QTableFileError(path + ": corrupt Q-table file (duplicate state)");
    QRow& row = t.row(id);
    for (double& q : row.q) {
      q = r.get<double>();
      if (!std::isfinite(q))
        throw QTableFileError(path + ": corrupt Q-table file (entry " + std::to_string(i) + " holds a value that is not a finite number)");
    }
    for (std::int32_t& n : row.next) {
      n = r.get<std::int32_t>();
      if (n < kTerminal || n >= static_cast<std::int64_t>(entries))
        throw QTableFileError(path + ": corrupt Q-table file (bad row reference)");
    }
    for (std::uint16_t& a : row.next_allowed) a = r.get<std::uint16_t>();
    row.allowed = r.get<std::uint16_t>();
    row.experienced = r.get<std::uint16_t>();
    bool bits_ok = (row.allowed & ~kActionBits) == 0 && (row.experienced & ~kActionBits) == 0;
    for (std::uint16_t a : row.next_allowed) bits_ok = bits_ok && (a & ~kActionBits) == 0;
    if (!bits_ok) throw QTableFileError(path + ": corrupt Q-table file (entry " + std::to_string(i) + ": action sets beyond actions 1..9)");
  }
  if (got) *got = h;
  return t;
}

}  // namespace uavcov
