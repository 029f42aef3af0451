#pragma once
// Small, portable pseudo-random generator for everything in seeddem that
// needs randomness (seed sizes, insertion positions, orientations).
//
// Why not <random>: the engines are portable, but the distributions
// (std::normal_distribution, std::uniform_real_distribution, ...) are
// implementation-defined, so the same seed gives different runs with
// libstdc++, libc++ and MSVC. Rng fixes the whole chain:
//   - state: xoshiro256** (Blackman & Vigna 2018, https://prng.di.unimi.it/),
//     period 2^256 - 1, seeded from one 64-bit value through SplitMix64
//     (Steele, Lea & Flood 2014), as the xoshiro authors recommend;
//   - uniform(): the top 53 bits of next() times 2^-53, in [0, 1);
//   - normal(): Marsaglia's polar form of the Box–Muller transform; it makes
//     two independent N(0,1) values per accepted pair and caches the second.
// next() and uniform() are bitwise identical on every platform. normal()
// uses std::log and std::sqrt; sqrt is exact (IEEE 754) and log is the only
// libm call, so streams agree wherever log is correctly rounded (glibc) and
// can differ in the last bit elsewhere.
//
// An Rng is a value: copy it to fork an identical stream. It is not
// thread-safe; give each thread or each task its own Rng (e.g. seeded with
// Rng::mix(run_seed, task_index)).
#include <cmath>
#include <cstdint>

namespace seeddem::dem {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) {
    std::uint64_t sm = seed;
    for (std::uint64_t& w : s_) w = splitMix64(sm);
  }

  /// Next 64 random bits (xoshiro256**).
  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  /// Uniform double in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

  /// Uniform double in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

  /// Uniform integer in [0, n) for n >= 1, without modulo bias (rejection).
  std::uint64_t uniformInt(std::uint64_t n) {
    if (n <= 1) return 0;
    const std::uint64_t limit = UINT64_MAX - UINT64_MAX % n;  // multiple of n
    std::uint64_t x;
    do {
      x = next();
    } while (x >= limit);
    return x % n;
  }

  /// Standard normal N(0, 1) (polar Box–Muller; every second call returns
  /// the cached partner of the previous pair).
  double normal() {
    if (has_cached_) {
      has_cached_ = false;
      return cached_;
    }
    double u, v, s;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    cached_ = v * f;
    has_cached_ = true;
    return u * f;
  }

  /// Normal N(mean, sd^2); sd is the standard deviation.
  double normal(double mean, double sd) { return mean + sd * normal(); }

  /// Combines a seed and a stream index into a new seed (SplitMix64 of the
  /// pair), for independent per-task generators: Rng(Rng::mix(seed, i)).
  static std::uint64_t mix(std::uint64_t seed, std::uint64_t index) {
    std::uint64_t x = seed ^ (index * 0xD1B54A32D192ED03ULL);
    return splitMix64(x);
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  /// SplitMix64 step: advances `x` and returns the next output.
  static std::uint64_t splitMix64(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }

  std::uint64_t s_[4];
  double cached_ = 0.0;
  bool has_cached_ = false;
};

}  // namespace seeddem::dem
