#pragma once
// A small, portable random number generator for the simulation: SplitMix64 (Steele, Lea,
// Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014). The standard library's
// distributions are implementation-defined, so uniform and normal variates are computed here
// (53-bit uniform; Box-Muller normal): a seed gives the same numbers on every platform.
#include <cstdint>
#include <string>

namespace safelane {

class SimRandom {
 public:
  explicit SimRandom(std::uint64_t seed = 1) : state_(seed) {}
  std::uint64_t NextU64();
  double Uniform01();                     ///< in [0, 1)
  double Uniform(double lo, double hi);   ///< in [lo, hi); lo when lo == hi
  int UniformInt(int lo, int hi);         ///< in [lo, hi], inclusive
  double Normal(double mean = 0.0, double stddev = 1.0);
  /// A seed for a sub-stream (episode k of a run): mixes `seed` and `index` with SplitMix64.
  static std::uint64_t Derive(std::uint64_t seed, std::uint64_t index);

 private:
  std::uint64_t state_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

/// A closed interval [min, max] of a uniformly sampled parameter.
struct UniformRange {
  double min = 0.0;
  double max = 0.0;
  double Sample(SimRandom& rng) const { return rng.Uniform(min, max); }
  double Mid() const { return 0.5 * (min + max); }
  /// Throws InvalidParameter naming `prefix` unless lo <= min <= max <= hi (finite).
  void Validate(const std::string& prefix, double lo, double hi) const;
};

}  // namespace safelane
