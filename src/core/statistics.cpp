#include "safelane/core/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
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

}  // namespace safelane
