// Q-tables over the state (4.1) with the restricted rows of §5.1.
//
// A state key is the agent's fused γ-map as k·l bits followed by one 16-bit slot per agent:
// the index + 1 of that agent's current γ point, 0 for an agent out of range ((-1, -1) in
// (4.1)). Keys live in one contiguous array and rows in another; an open-addressing index
// finds them. No entry owns heap memory.
#pragma once
#include <cstdint>
#include <vector>

#include "uavcov/actions.h"
#include "uavcov/decision.h"
#include "uavcov/grid.h"

namespace uavcov {

constexpr std::int32_t kNoNext = -1;    // (s, a) never experienced
constexpr std::int32_t kTerminal = -2;  // (s, a) led to a state without a row (case 3, episode end)

struct QRow {
  double q[kActions] = {};        // Q(s, a) for a = 1..9 at q[a - 1]
  std::int32_t next[kActions];    // MC-Q's mpg: the row of s' after (s, a), kNoNext, kTerminal
  std::uint16_t next_allowed[kActions] = {};  // A^p at that s' (the actions possible there)
  std::uint16_t allowed = 0;      // the actions this state has offered (restricted row)
  std::uint16_t experienced = 0;  // the actions taken from this state
  QRow() {
    for (auto& n : next) n = kNoNext;
  }
  double& at(int a) { return q[a - 1]; }
  double at(int a) const { return q[a - 1]; }
};

class StateKeyBuilder {
 public:
  StateKeyBuilder(const Grid& g, int agents);
  int words() const { return words_; }
  // Writes the key of agent `self` at a decision: its map, its own current point and its
  // neighbours' current points.
  void build(const DecisionContext& ctx, std::uint64_t* out) const;

 private:
  const Grid* grid_;
  int map_words_, words_;
};

class QTable {
 public:
  explicit QTable(int key_words);
  int key_words() const { return key_words_; }
  std::size_t size() const { return rows_.size(); }
  // Row index of a key, or -1.
  std::int32_t find(const std::uint64_t* key) const;
  // Row index of a key, inserting an all-zero row if absent.
  std::int32_t insert(const std::uint64_t* key);
  QRow& row(std::int32_t i) { return rows_[static_cast<std::size_t>(i)]; }
  const QRow& row(std::int32_t i) const { return rows_[static_cast<std::size_t>(i)]; }
  const std::uint64_t* key(std::int32_t i) const { return &keys_[static_cast<std::size_t>(i) * static_cast<std::size_t>(key_words_)]; }
  // Bytes held: keys, rows and index.
  std::size_t memory_bytes() const;
  friend bool operator==(const QTable& a, const QTable& b);

 private:
  std::uint64_t hash(const std::uint64_t* key) const;
  void grow();

  int key_words_;
  std::vector<std::uint64_t> keys_;
  std::vector<QRow> rows_;
  std::vector<std::int32_t> index_;  // power-of-two size, -1 = empty, load <= 1/2
};

// A hash of every key and Q-value, in row order: equal tables have equal checksums.
std::uint64_t table_checksum(const QTable& t);

// max over the actions of `allowed` of row.q, 0 when `allowed` is empty.
double max_q(const QRow& row, ActionSet allowed);

}  // namespace uavcov
