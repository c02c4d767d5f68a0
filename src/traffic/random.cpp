#include "safelane/traffic/random.hpp"

#include <cmath>

#include "safelane/core/error.hpp"
#include "safelane/core/math.hpp"

namespace safelane {

std::uint64_t SimRandom::NextU64() {
  // SplitMix64 (Steele, Lea, Flood 2014).
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double SimRandom::Uniform01() { return static_cast<double>(NextU64() >> 11) * (1.0 / 9007199254740992.0); }

double SimRandom::Uniform(double lo, double hi) { return lo == hi ? lo : lo + (hi - lo) * Uniform01(); }

int SimRandom::UniformInt(int lo, int hi) {
  if (hi <= lo) return lo;
  const std::uint64_t span = static_cast<std::uint64_t>(hi - lo) + 1;
  return lo + static_cast<int>(NextU64() % span);  // bias < span / 2^64: negligible here
}

double SimRandom::Normal(double mean, double stddev) {
  if (has_spare_) {
    has_spare_ = false;
    return mean + stddev * spare_;
  }
  // Box-Muller on (0, 1] x [0, 1).
  const double u1 = 1.0 - Uniform01();
  const double u2 = Uniform01();
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(2.0 * kPi * u2);
  has_spare_ = true;
  return mean + stddev * r * std::cos(2.0 * kPi * u2);
}

std::uint64_t SimRandom::Derive(std::uint64_t seed, std::uint64_t index) {
  SimRandom r(seed ^ (0xD1B54A32D192ED03ULL * (index + 1)));
  r.NextU64();
  return r.NextU64();
}

void UniformRange::Validate(const std::string& prefix, double lo, double hi) const {
  detail::RequireInRange(min, lo, hi, prefix + ".min");
  detail::RequireInRange(max, lo, hi, prefix + ".max");
  if (max < min) throw InvalidParameter(prefix, "max must be >= min");
}

}  // namespace safelane
