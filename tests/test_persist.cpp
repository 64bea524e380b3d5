#include <catch2/catch.hpp>
#include <cmath>
#include <csignal>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <sys/wait.h>
#include <unistd.h>

#include "uavcov/persist.h"

using namespace uavcov;
using Catch::Matchers::Contains;

namespace {
std::string tmpdir() {
  static int n = 0;
  const std::string d = "/tmp/uavcov-persist-" + std::to_string(::getpid()) + "-" + std::to_string(n++);
  std::system(("rm -rf " + d + " && mkdir -p " + d).c_str());
  return d;
}

QTable sample(int entries, double base, int key_words = 2) {
  QTable t(key_words);
  std::vector<std::uint64_t> k(static_cast<std::size_t>(key_words));
  for (int i = 0; i < entries; ++i) {
    k[0] = static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ULL;
    k.back() = static_cast<std::uint64_t>(i);
    QRow& r = t.row(t.insert(k.data()));
    for (int a = 1; a <= 9; ++a) r.at(a) = base + i * 0.5 - a;
    r.next[2] = i > 0 ? i - 1 : kTerminal;
    r.next_allowed[2] = 0x14;
    r.allowed = 0x3FE;
    r.experienced = 0x8;
  }
  return t;
}

QTableHeader header() {
  QTableHeader h;
  h.algorithm = Algorithm::Mcq;
  h.agent = 1;
  h.agents = 3;
  h.scenario_hash = 0xABCDEF;
  h.episodes = 42;
  h.training_ticks = 12345;
  h.rng = {1, 2, 3, 4};
  return h;
}

std::vector<char> bytes(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<char>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
void put(const std::string& p, const std::vector<char>& b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(b.data(), static_cast<std::streamsize>(b.size()));
}
std::string load_error(const std::string& p, QTableHeader expect = header()) {
  try {
    load_qtable(p, expect, 2);
  } catch (const QTableFileError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("Q-table save/load round trip keeps every bit and the header", "[persist]") {
  const std::string d = tmpdir(), p = d + "/a.qt";
  const QTable t = sample(1000, 3.25);
  save_qtable(p, t, header());
  QTableHeader got;
  const QTable back = load_qtable(p, header(), 2, &got);
  CHECK(back == t);
  CHECK(got.episodes == 42);
  CHECK(got.training_ticks == 12345);
  CHECK(got.rng == std::array<std::uint64_t, 4>{1, 2, 3, 4});
  // Lookups work in the loaded table.
  CHECK(back.find(t.key(500)) == 500);
  std::system(("rm -rf " + d).c_str());
}

TEST_CASE("corrupt, truncated and foreign Q-table files are refused whole", "[persist][bad-input]") {
  const std::string d = tmpdir(), p = d + "/a.qt";
  save_qtable(p, sample(50, 1.0), header());
  const auto good = bytes(p);

  auto flipped = good;
  flipped[good.size() / 2] ^= 0x40;
  put(p, flipped);
  CHECK(load_error(p) == p + ": corrupt Q-table file (checksum mismatch)");

  put(p, std::vector<char>(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(good.size() - 100)));
  CHECK_THAT(load_error(p), Contains(p + ": truncated Q-table file"));
  put(p, std::vector<char>(good.begin(), good.begin() + 20));
  CHECK_THAT(load_error(p), Contains("truncated"));

  auto junk = good;
  junk[0] = 'X';
  put(p, junk);
  CHECK(load_error(p) == p + ": not a uavcov Q-table file");

  put(p, good);
  QTableHeader other = header();
  other.scenario_hash = 0x1234;
  CHECK(load_error(p, other) == p + ": Q-table is for scenario 0000000000abcdef, expected 0000000000001234");
  other = header();
  other.agent = 2;
  CHECK(load_error(p, other) == p + ": Q-table is for agent 1, expected 2");
  other = header();
  other.algorithm = Algorithm::Miq;
  CHECK(load_error(p, other) == p + ": Q-table is for algorithm mcq, expected miq");
  CHECK_THAT(load_error(d + "/missing.qt"), Contains("cannot open Q-table file"));
  CHECK(load_error(p).empty());
  std::system(("rm -rf " + d).c_str());
}

TEST_CASE("a save killed at any moment leaves the old file intact", "[persist]") {
  const std::string d = tmpdir(), p = d + "/a.qt";
  const QTable old_table = sample(2000, 1.0);
  const QTable new_table = sample(200000, 9.0);  // ~30 MB: a save takes a while
  save_qtable(p, old_table, header());
  int killed_mid_write = 0;
  for (int delay_us : {0, 2000, 5000, 10000, 20000, 40000}) {
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
      for (;;) save_qtable(p, new_table, header());  // until killed
    }
    ::usleep(static_cast<useconds_t>(delay_us));
    ::kill(child, SIGKILL);
    int st = 0;
    ::waitpid(child, &st, 0);
    REQUIRE(WIFSIGNALED(st));
    // Whatever the moment, the file is the old table or the new one, never a torn one.
    const QTable t = load_qtable(p, header(), 2);
    const bool is_old = t == old_table, is_new = t == new_table;
    CHECK((is_old || is_new));
    killed_mid_write += is_old;
    if (is_new) save_qtable(p, old_table, header());
  }
  CHECK(killed_mid_write > 0);  // at least one kill landed during a save
  std::system(("rm -rf " + d).c_str());
}

namespace {
// Re-signs a tampered file: recomputes the trailing FNV-1a-64 as the writer does.
void resign(std::vector<char>& b) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (std::size_t i = 0; i + 8 < b.size(); ++i) {
    h ^= static_cast<unsigned char>(b[i]);
    h *= 0x100000001b3ULL;
  }
  std::memcpy(&b[b.size() - 8], &h, 8);
}
constexpr std::size_t kHeader = 8 + 6 * 4 + 3 * 8 + 4 * 8 + 8;
}  // namespace

TEST_CASE("a re-signed Q-table holding NaN, infinity or impossible action sets is refused", "[persist][bad-input]") {
  const std::string d = tmpdir(), p = d + "/a.qt";
  save_qtable(p, sample(10, 1.0), header());
  const auto good = bytes(p);
  const std::size_t q0 = kHeader + 2 * 8;  // entry 0: two key words, then q[0]
  for (double bad : {std::nan(""), HUGE_VAL, -HUGE_VAL}) {
    auto b = good;
    std::memcpy(&b[q0 + 3 * 8], &bad, 8);
    resign(b);
    put(p, b);
    CHECK(load_error(p) == p + ": corrupt Q-table file (entry 0 holds a value that is not a finite number)");
  }
  auto b = good;
  const std::size_t allowed0 = q0 + 9 * 8 + 9 * 4 + 9 * 2;
  b[allowed0] = 1;  // bit 0: "action 0"
  resign(b);
  put(p, b);
  CHECK(load_error(p) == p + ": corrupt Q-table file (entry 0: action sets beyond actions 1..9)");
  // An entry count that cannot fit is refused before anything is allocated.
  b = good;
  const std::uint64_t huge = 1ULL << 60;
  std::memcpy(&b[kHeader - 8], &huge, 8);
  resign(b);
  put(p, b);
  CHECK_THAT(load_error(p), Contains("corrupt Q-table file (1152921504606846976 entries"));
  // Not a file at all.
  CHECK(load_error(d) == d + ": cannot read Q-table file: it is a directory");
  std::system(("rm -rf " + d).c_str());
}
