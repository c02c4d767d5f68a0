#include "safelane/core/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

namespace safelane {

double Quantile(std::vector<double> values, double q, NonFinite non_finite, double empty_result) {
  if (!(q >= 0.0 && q <= 1.0)) throw std::invalid_argument("Quantile: q must be in [0, 1], got " + std::to_string(q));
  if (non_finite == NonFinite::kDrop)
    values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }),
                 values.end());
  else if (std::any_of(values.begin(), values.end(), [](double v) { return std::isnan(v); }))
    return std::numeric_limits<double>::quiet_NaN();
  if (values.empty()) return empty_result;
  std::sort(values.begin(), values.end());
  const double pos = q * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  const double a = values[lo], b = values[hi];
  // Infinite order statistics only reach here with kKeep: 0 * inf would give NaN on the order
  // statistic itself, so it is returned as is (finite values take the general formula, whose
  // rounding the results of the project were computed with).
  if (!std::isfinite(a) || !std::isfinite(b)) {
    if (pos == static_cast<double>(lo) || a == b) return a;
    if (std::isinf(a) && std::isinf(b)) return std::numeric_limits<double>::quiet_NaN();  // -inf .. +inf
    return std::isinf(a) ? a : b;
  }
  return a + (pos - static_cast<double>(lo)) * (b - a);
}

namespace {

// P(|T| <= t) for Student's t with integer nu (A&S 26.7.3 odd, 26.7.4 even), theta = atan(t / sqrt(nu)).
double StudentTCentralProbability(double t, int nu) {
  const double theta = std::atan(t / std::sqrt(static_cast<double>(nu)));
  const double c = std::cos(theta), s = std::sin(theta), c2 = c * c;
  constexpr double kPi = 3.14159265358979323846;
  if (nu % 2 == 1) {
    if (nu == 1) return 2.0 * theta / kPi;
    double term = c, sum = c;  // c (1 + 2/3 c^2 + 2*4/(3*5) c^4 + ...), up to c^(nu-2)
    for (int k = 2; k <= nu - 3; k += 2) {
      term *= c2 * k / (k + 1.0);
      sum += term;
    }
    return 2.0 / kPi * (theta + s * sum);
  }
  double term = 1.0, sum = 1.0;  // 1 + 1/2 c^2 + 1*3/(2*4) c^4 + ..., up to c^(nu-2)
  for (int k = 1; k <= nu - 3; k += 2) {
    term *= c2 * k / (k + 1.0);
    sum += term;
  }
  return s * sum;
}

// The standard normal quantile by bisection on erfc (only used above 1000 degrees of freedom).
double NormalQuantile(double p) {
  double lo = -40.0, hi = 40.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

double StudentTCritical(int dof, double coverage) {
  if (dof < 1) throw std::invalid_argument("StudentTCritical: dof must be >= 1, got " + std::to_string(dof));
  if (!(coverage > 0.0 && coverage < 1.0))
    throw std::invalid_argument("StudentTCritical: coverage must be in (0, 1), got " + std::to_string(coverage));
  if (dof > 1000) {  // A&S 26.7.5, four terms
    const double x = NormalQuantile(0.5 + 0.5 * coverage), n = dof, x2 = x * x;
    const double g1 = (x2 + 1.0) * x / 4.0;
    const double g2 = ((5.0 * x2 + 16.0) * x2 + 3.0) * x / 96.0;
    const double g3 = (((3.0 * x2 + 19.0) * x2 + 17.0) * x2 - 15.0) * x / 384.0;
    const double g4 = ((((79.0 * x2 + 776.0) * x2 + 1482.0) * x2 - 1920.0) * x2 - 945.0) * x / 92160.0;
    return x + g1 / n + g2 / (n * n) + g3 / (n * n * n) + g4 / (n * n * n * n);
  }
  double lo = 0.0, hi = 1.0;
  while (StudentTCentralProbability(hi, dof) < coverage) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-13 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (StudentTCentralProbability(mid, dof) < coverage ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

BootstrapInterval BootstrapMean(const std::vector<double>& values, double coverage, int resamples, std::uint64_t seed) {
  if (resamples < 1) throw std::invalid_argument("BootstrapMean: resamples must be at least 1");
  if (!(coverage > 0.0 && coverage < 1.0)) throw std::invalid_argument("BootstrapMean: coverage must be in (0, 1)");
  std::vector<double> v;
  for (double x : values)
    if (std::isfinite(x)) v.push_back(x);
  BootstrapInterval b;
  b.count = static_cast<int>(v.size());
  if (v.empty()) {
    b.mean = b.lower = b.upper = std::numeric_limits<double>::quiet_NaN();
    return b;
  }
  const std::size_t n = v.size();
  double sum = 0.0;
  for (double x : v) sum += x;
  b.mean = sum / static_cast<double>(n);
  std::mt19937_64 rng(seed);
  std::vector<double> means(static_cast<std::size_t>(resamples));
  for (double& m : means) {
    double s = 0.0;
    for (std::size_t i = 0; i < n; ++i) s += v[static_cast<std::size_t>(rng() % n)];
    m = s / static_cast<double>(n);
  }
  b.lower = Quantile(means, 0.5 * (1.0 - coverage), NonFinite::kKeep, b.mean);
  b.upper = Quantile(means, 0.5 * (1.0 + coverage), NonFinite::kKeep, b.mean);
  return b;
}

}  // namespace safelane
