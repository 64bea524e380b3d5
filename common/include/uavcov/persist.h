// Q-table files: versioned binary, header + entries + checksum, written atomically.
//
// Layout (little-endian), version 1:
//   "UAVCOVQ\0"  u32 version  u32 algorithm (0 mcq, 1 miq)  u32 agent  u32 agents
//   u32 key_words  u32 reserved  u64 scenario_hash  u64 episodes  u64 training_ticks
//   u64 rng[4]  u64 entries
//   entries x { u64 key[key_words], f64 q[9], i32 next[9], u16 next_allowed[9],
//               u16 allowed, u16 experienced }
//   u64 FNV-1a-64 of every byte before it
// A file is written to `<path>.tmp.<pid>`, fsync'd, renamed over `path`, and the folder is
// fsync'd: a crash leaves the old file or the new one, never a torn one. Loading checks
// everything and builds a fresh table, so a bad file is refused whole.
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>

#include "uavcov/decision.h"
#include "uavcov/qtable.h"
#include "uavcov/rng.h"

namespace uavcov {

class QTableFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct QTableHeader {
  std::uint32_t version = 1;
  Algorithm algorithm = Algorithm::Miq;
  std::uint32_t agent = 0;
  std::uint32_t agents = 0;
  std::uint64_t scenario_hash = 0;
  std::uint64_t episodes = 0;        // training episodes behind this table
  std::uint64_t training_ticks = 0;  // MI-Q's t of (5.11)
  std::array<std::uint64_t, 4> rng{};  // the agent's generator (MI-Q exploration)
};

constexpr std::uint32_t kQTableVersion = 1;
// The largest Q-table file read (about 11 million entries of the paper's key size).
constexpr std::size_t kMaxQTableBytes = std::size_t{2} << 30;

void save_qtable(const std::string& path, const QTable& table, const QTableHeader& header);

// Refuses (QTableFileError naming the path and the reason) a missing, truncated, corrupt or
// foreign file, one that is no regular file, one holding values that are not finite or
// action sets beyond 1..9, or one whose algorithm, agent, agent count, key size or scenario
// hash differ from `expect`.
QTable load_qtable(const std::string& path, const QTableHeader& expect, int key_words, QTableHeader* got = nullptr);

}  // namespace uavcov
