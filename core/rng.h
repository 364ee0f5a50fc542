#pragma once
// Seeding rule (method.md, conventions): every random stream is seeded from
//   splitmix64-hash(run seed, hash(stream tag), index)
// so neighbouring run seeds and neighbouring env indices never share a stream.
// The generator is xoshiro256**; every distribution is written here, so results do not
// depend on the standard library's implementation-defined distributions.
#include <array>
#include <cmath>
#include <cstdint>
#include <string_view>

namespace metarl {

constexpr uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27U)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31U);
}

// FNV-1a over the tag's bytes, finished by splitmix64.
constexpr uint64_t hash_tag(std::string_view tag) {
  uint64_t h = 0xCBF29CE484222325ULL;
  for (char c : tag) h = (h ^ static_cast<uint8_t>(c)) * 0x100000001B3ULL;
  return splitmix64(h);
}

constexpr uint64_t stream_seed(uint64_t run_seed, std::string_view tag, uint64_t index) {
  return splitmix64(splitmix64(splitmix64(run_seed) ^ hash_tag(tag)) ^ splitmix64(index + 0x5851F42D4C957F2DULL));
}

class Rng {
 public:
  using State = std::array<uint64_t, 4>;

  explicit Rng(uint64_t seed = 0) { this->seed(seed); }
  Rng(uint64_t run_seed, std::string_view tag, uint64_t index) { seed(stream_seed(run_seed, tag, index)); }

  void seed(uint64_t seed) {
    uint64_t x = seed;
    for (auto& word : s_) {
      x = splitmix64(x);
      word = x;
    }
  }

  uint64_t next_u64() {
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17U;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next_u64() >> 11U) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  bool bernoulli(double p) { return uniform() < p; }
  // Uniform integer in [0, n) by rejection (no modulo bias).
  uint64_t below(uint64_t n) {
    const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
    uint64_t x = 0;
    do {
      x = next_u64();
    } while (x >= limit);
    return x % n;
  }
  // Standard normal by Box-Muller (one value per call; no cached second value, so the
  // state is exactly the four words).
  double normal() {
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  // Index drawn from unnormalised non-negative weights w[0..n).
  template <typename T>
  int categorical(const T* w, int n) {
    double total = 0;
    for (int i = 0; i < n; ++i) total += w[i];
    double u = uniform() * total;
    for (int i = 0; i < n; ++i) {
      u -= w[i];
      if (u < 0) return i;
    }
    for (int i = n - 1; i >= 0; --i)
      if (w[i] > 0) return i;
    return n - 1;
  }

  const State& state() const { return s_; }
  void set_state(const State& s) { s_ = s; }

 private:
  static constexpr uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  State s_{};
};

}  // namespace metarl
