// Explicit, seeded random numbers. No global generator exists anywhere in uavcov.
//
// Seed derivation rule (docs/model.md, "Seeds"):
//   derive_seed(parent, stream, index) = splitmix64(splitmix64(splitmix64(parent) ^ stream) + index)
// with the stream constants below, so every consumer of randomness (initial positions of
// the j-th initial condition, agent i's exploration) has its own independent stream that
// depends only on the run seed. The generator is xoshiro256** seeded by splitmix64, and a
// uniform double in [0, 1) is (next() >> 11) * 2^-53: identical on every platform, unlike
// std::uniform_real_distribution whose algorithm is implementation-defined.
#pragma once
#include <array>
#include <cstdint>

namespace uavcov {

std::uint64_t splitmix64(std::uint64_t x);

namespace stream {
constexpr std::uint64_t kInitialPositions = 0x1a17'0000'0000'0001ULL;
constexpr std::uint64_t kAgent = 0x1a17'0000'0000'0002ULL;
constexpr std::uint64_t kRun = 0x1a17'0000'0000'0003ULL;
constexpr std::uint64_t kFaults = 0x1a17'0000'0000'0004ULL;  // injected link losses (faults.h)
}  // namespace stream

std::uint64_t derive_seed(std::uint64_t parent, std::uint64_t stream, std::uint64_t index);

// A uniform double in [0, 1) that depends only on its key (a counter-based draw): splitmix64
// chained over the seed and the parts. Any process computes the same number for the same
// key, in any order; the injected faults draw this way.
double keyed_uniform(std::uint64_t seed, std::uint64_t a, std::uint64_t b, std::uint64_t c, std::uint64_t d);

class Rng {
 public:
  explicit Rng(std::uint64_t seed);
  std::uint64_t next();
  // Uniform in [0, 1).
  double uniform();
  // Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n), n > 0, without modulo bias.
  std::uint32_t below(std::uint32_t n);
  // The whole generator state, for checkpoints.
  std::array<std::uint64_t, 4> state() const { return {s_[0], s_[1], s_[2], s_[3]}; }
  void set_state(const std::array<std::uint64_t, 4>& s) {
    for (int i = 0; i < 4; ++i) s_[i] = s[static_cast<std::size_t>(i)];
  }

 private:
  std::uint64_t s_[4];
};

}  // namespace uavcov
