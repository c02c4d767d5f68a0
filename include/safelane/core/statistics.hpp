#pragma once
// Sample statistics used by the metrics, the Monte-Carlo summaries, the NMPC benchmark and the
// lane-change analysis: one definition of a quantile for all of them.
#include <cstdint>
#include <vector>

namespace safelane {

/// What Quantile does with the values that are NaN or +-infinity. The callers differ: a metric
/// that is undefined in some episodes (no leader, so no time to collision) is left out of its
/// statistics, while solve times and iteration counts are always finite.
enum class NonFinite {
  kDrop,  ///< removed before ranking; the quantile is that of the finite values
  kKeep,  ///< ranked with the others (-inf first, +inf last); a NaN anywhere makes the result NaN
};

/// Quantile q in [0, 1] by linear interpolation between order statistics (Hyndman & Fan 1996,
/// definition 7; numpy's default): with the n values sorted, x_0 <= ... <= x_{n-1}, h = q (n - 1)
/// and l = floor(h), the result is x_l + (h - l) (x_{l+1} - x_l) (x_{n-1} when l = n - 1). q = 0
/// gives the minimum, q = 1 the maximum, a single value is returned for every q.
/// With kKeep an infinite order statistic on which h falls is returned as is, and between a
/// finite and an infinite value the result is that infinity (between -inf and +inf: NaN).
/// `empty_result` is returned when no value is left (an empty sample, or every value dropped);
/// the callers choose NaN ("undefined") or 0.
/// Throws std::invalid_argument when q is not in [0, 1].
double Quantile(std::vector<double> values, double q, NonFinite non_finite, double empty_result);

/// The two-sided critical value of Student's t distribution with `dof` >= 1 degrees of freedom:
/// the t with P(|T| <= t) = `coverage` (0.95 gives 12.706 for 1, 2.776 for 4, 1.984 for 100).
/// P(|T| <= t) is the closed form for integer degrees of freedom (Abramowitz & Stegun 1964,
/// 26.7.3 and 26.7.4), inverted by bisection; above 1000 degrees of freedom the expansion of
/// A&S 26.7.5 about the normal quantile (error below 1e-9 there). Throws std::invalid_argument
/// for dof < 1 or coverage outside (0, 1).
double StudentTCritical(int dof, double coverage);

/// A mean and its percentile-bootstrap interval (Efron & Tibshirani 1993, ch. 13): the
/// (1 - coverage)/2 and (1 + coverage)/2 quantiles (Quantile above) of the means of `resamples`
/// resamples with replacement of the finite values. The resampling draws indices with
/// std::mt19937_64 seeded with `seed` (index = draw mod n, the same on every platform), so the
/// interval is reproducible. An empty sample gives NaN for all three, a single value that value.
/// Throws std::invalid_argument for resamples < 1 or coverage outside (0, 1).
struct BootstrapInterval {
  double mean = 0.0, lower = 0.0, upper = 0.0;
  int count = 0;  ///< finite values used
};
BootstrapInterval BootstrapMean(const std::vector<double>& values, double coverage, int resamples, std::uint64_t seed);

}  // namespace safelane
