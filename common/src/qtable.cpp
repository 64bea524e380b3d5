#include "uavcov/qtable.h"

#include <algorithm>
#include <cstring>
#include <limits>

namespace uavcov {

StateKeyBuilder::StateKeyBuilder(const Grid& g, int agents)
    : grid_(&g), map_words_((g.cells() + 63) / 64), words_(map_words_ + (agents + 3) / 4) {}

void StateKeyBuilder::build(const DecisionContext& ctx, std::uint64_t* out) const {
  const auto& w = ctx.map->words();
  std::copy(w.begin(), w.end(), out);
  std::uint64_t* slots = out + map_words_;
  std::fill(slots, out + words_, 0);
  auto put = [&](int agent, Cell c) {
    const auto v = static_cast<std::uint64_t>(c.valid() ? grid_->index(c) + 1 : 0);
    slots[agent / 4] |= v << (16 * (agent % 4));
  };
  put(ctx.agent, ctx.current);
  for (int j = 0; j < ctx.neighbour_count; ++j) put(ctx.neighbours[j].id, ctx.neighbours[j].current);
}

QTable::QTable(int key_words) : key_words_(key_words), index_(64, -1) {}

std::uint64_t QTable::hash(const std::uint64_t* key) const {
  std::uint64_t h = 0x51afd7ed558ccd1dULL;
  for (int i = 0; i < key_words_; ++i) {
    h ^= key[i];
    h *= 0x9E3779B97F4A7C15ULL;
    h ^= h >> 29;
  }
  return h;
}

std::int32_t QTable::find(const std::uint64_t* key) const {
  const std::size_t mask = index_.size() - 1;
  for (std::size_t s = hash(key) & mask;; s = (s + 1) & mask) {
    const std::int32_t r = index_[s];
    if (r < 0) return -1;
    if (std::memcmp(this->key(r), key, sizeof(std::uint64_t) * static_cast<std::size_t>(key_words_)) == 0) return r;
  }
}

std::int32_t QTable::insert(const std::uint64_t* key) {
  if ((rows_.size() + 1) * 2 > index_.size()) grow();
  const std::size_t mask = index_.size() - 1;
  for (std::size_t s = hash(key) & mask;; s = (s + 1) & mask) {
    const std::int32_t r = index_[s];
    if (r < 0) {
      const auto id = static_cast<std::int32_t>(rows_.size());
      keys_.insert(keys_.end(), key, key + key_words_);
      rows_.emplace_back();
      index_[s] = id;
      return id;
    }
    if (std::memcmp(this->key(r), key, sizeof(std::uint64_t) * static_cast<std::size_t>(key_words_)) == 0) return r;
  }
}

void QTable::grow() {
  std::vector<std::int32_t> bigger(index_.size() * 2, -1);
  const std::size_t mask = bigger.size() - 1;
  for (std::int32_t r = 0; r < static_cast<std::int32_t>(rows_.size()); ++r) {
    std::size_t s = hash(key(r)) & mask;
    while (bigger[s] >= 0) s = (s + 1) & mask;
    bigger[s] = r;
  }
  index_.swap(bigger);
}

std::size_t QTable::memory_bytes() const {
  return keys_.capacity() * sizeof(std::uint64_t) + rows_.capacity() * sizeof(QRow) +
         index_.capacity() * sizeof(std::int32_t);
}

bool operator==(const QTable& a, const QTable& b) {
  if (a.key_words_ != b.key_words_ || a.rows_.size() != b.rows_.size() || a.keys_ != b.keys_) return false;
  for (std::size_t i = 0; i < a.rows_.size(); ++i) {
    const QRow &x = a.rows_[i], &y = b.rows_[i];
    if (x.allowed != y.allowed || x.experienced != y.experienced) return false;
    for (int k = 0; k < kActions; ++k)
      if (x.q[k] != y.q[k] || x.next[k] != y.next[k] || x.next_allowed[k] != y.next_allowed[k]) return false;
  }
  return true;
}

std::uint64_t table_checksum(const QTable& t) {
  std::uint64_t h = 0x9ae16a3b2f90404fULL;
  auto mix = [&h](std::uint64_t v) { h = (h ^ v) * 0x100000001b3ULL; h ^= h >> 32; };
  for (std::int32_t i = 0; i < static_cast<std::int32_t>(t.size()); ++i) {
    for (int w = 0; w < t.key_words(); ++w) mix(t.key(i)[w]);
    for (double q : t.row(i).q) {
      std::uint64_t b;
      std::memcpy(&b, &q, 8);
      mix(b);
    }
  }
  return h;
}

double max_q(const QRow& row, ActionSet allowed) {
  if (allowed.empty()) return 0.0;
  double m = -std::numeric_limits<double>::infinity();
  for (int a = 1; a <= kActions; ++a)
    if (allowed.has(a)) m = std::max(m, row.at(a));
  return m;
}

}  // namespace uavcov
