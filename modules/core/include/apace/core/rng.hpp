#pragma once
// Seeded random numbers whose sequence is defined here (not by the standard library's
// distributions, which differ between implementations), so seeds reproduce across builds.
#include <cstdint>

namespace apace {

// Constructor and next_u64 are inline: per-pixel users (the renderer's image noise) take one
// draw per pixel.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) noexcept {
    for (auto& s : s_) s = splitmix64(seed);
  }
  std::uint64_t next_u64() noexcept {  // xoshiro256**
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
  double uniform01() noexcept;                // [0, 1), 53 random bits
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform01(); }
  double normal() noexcept;                   // standard normal, Box-Muller
  std::uint64_t below(std::uint64_t n) noexcept;  // [0, n), n > 0

 private:
  static std::uint64_t splitmix64(std::uint64_t& x) noexcept {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  static std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
};

}  // namespace apace
