// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
// A small, fast, seedable random generator (private): xoshiro256** (Blackman & Vigna 2018)
// seeded through splitmix64, with uniform and standard-normal draws (Marsaglia & Tsang's
// ziggurat, 2000: ~99 % of draws cost one table look-up). The EnKF draws 10 normals per member per
// frame, so this must be far cheaper than <random> or a polar method.

#include <array>
#include <cmath>
#include <cstdint>

namespace emonav {

/// splitmix64 step: a well-mixed 64-bit value from a state.
inline std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// A seed for stream `stream` of generator seed `seed` (e.g. one stream per track id).
inline std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t s = seed ^ (stream * 0xd1b54a32d192ed03ULL);
  return splitmix64(s);
}

class Rng {
 public:
  explicit Rng(std::uint64_t seed) {
    std::uint64_t s = seed;
    for (auto& w : s_) w = splitmix64(s);
  }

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

  /// Uniform on [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

  /// Standard normal.
  double normal() {
    const Ziggurat& z = ziggurat();
    for (;;) {
      const auto hz = static_cast<std::int32_t>(static_cast<std::uint32_t>(next() >> 32));
      const std::uint32_t iz = static_cast<std::uint32_t>(hz) & 127u;
      const std::uint32_t ahz =
          hz < 0 ? 0u - static_cast<std::uint32_t>(hz) : static_cast<std::uint32_t>(hz);
      const double x = hz * z.w[iz];
      if (ahz < z.k[iz]) return x;  // inside the layer's rectangle
      if (iz == 0) {                // the tail beyond r
        double tx, ty;
        do {
          tx = -std::log(1.0 - uniform()) / Ziggurat::kR;
          ty = -std::log(1.0 - uniform());
        } while (ty + ty < tx * tx);
        return hz > 0 ? Ziggurat::kR + tx : -Ziggurat::kR - tx;
      }
      if (z.f[iz] + uniform() * (z.f[iz - 1] - z.f[iz]) < std::exp(-0.5 * x * x)) return x;
    }
  }

 private:
  // Tables of the 128-layer ziggurat for the normal density (Marsaglia & Tsang 2000).
  struct Ziggurat {
    static constexpr double kR = 3.442619855899;       // start of the tail
    static constexpr double kV = 9.91256303526217e-3;  // area of each layer
    std::array<std::uint32_t, 128> k{};
    std::array<double, 128> w{};
    std::array<double, 128> f{};
    Ziggurat() {
      const double m1 = 2147483648.0;  // 2^31
      double dn = kR;
      double tn = dn;
      const double q = kV / std::exp(-0.5 * dn * dn);
      k[0] = static_cast<std::uint32_t>((dn / q) * m1);
      k[1] = 0;
      w[0] = q / m1;
      w[127] = dn / m1;
      f[0] = 1.0;
      f[127] = std::exp(-0.5 * dn * dn);
      for (int i = 126; i >= 1; --i) {
        dn = std::sqrt(-2.0 * std::log(kV / dn + std::exp(-0.5 * dn * dn)));
        k[static_cast<std::size_t>(i + 1)] = static_cast<std::uint32_t>((dn / tn) * m1);
        tn = dn;
        f[static_cast<std::size_t>(i)] = std::exp(-0.5 * dn * dn);
        w[static_cast<std::size_t>(i)] = dn / m1;
      }
    }
  };
  static const Ziggurat& ziggurat() {
    static const Ziggurat tables;
    return tables;
  }
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
};

}  // namespace emonav
