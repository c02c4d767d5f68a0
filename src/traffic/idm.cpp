#include "safelane/traffic/idm.hpp"

#include <algorithm>
#include <cmath>

#include "safelane/core/error.hpp"

namespace safelane {

void IdmParameters::Validate(const std::string& prefix) const {
  detail::RequireInRange(desired_speed_mps, 0.5, 70.0, prefix + ".desired_speed_mps");
  detail::RequireInRange(time_headway_s, 0.1, 5.0, prefix + ".time_headway_s");
  detail::RequireInRange(min_gap_m, 0.0, 20.0, prefix + ".min_gap_m");
  detail::RequireInRange(max_accel_mps2, 0.05, 10.0, prefix + ".max_accel_mps2");
  detail::RequireInRange(comfortable_decel_mps2, 0.05, 10.0, prefix + ".comfortable_decel_mps2");
  detail::RequireInRange(exponent, 1.0, 10.0, prefix + ".exponent");
}

double IdmDesiredGap(const IdmParameters& p, double v, double dv) {
  const double dyn = v * p.time_headway_s + v * dv / (2.0 * std::sqrt(p.max_accel_mps2 * p.comfortable_decel_mps2));
  return p.min_gap_m + std::max(0.0, dyn);
}

double IdmFreeAcceleration(const IdmParameters& p, double v) {
  return p.max_accel_mps2 * (1.0 - std::pow(std::max(v, 0.0) / p.desired_speed_mps, p.exponent));
}

double IdmAcceleration(const IdmParameters& p, double v, double gap_m, double leader_speed_mps) {
  const double free = IdmFreeAcceleration(p, v);
  if (!(gap_m < kNoLeaderGap)) return free;
  constexpr double kMinGap_m = 0.01;  // the interaction term is singular at s = 0
  const double s = std::max(gap_m, kMinGap_m);
  const double ratio = IdmDesiredGap(p, v, v - leader_speed_mps) / s;
  return free - p.max_accel_mps2 * ratio * ratio;
}

double IdmEquilibriumGap(const IdmParameters& p, double v) {
  const double r = 1.0 - std::pow(std::max(v, 0.0) / p.desired_speed_mps, p.exponent);
  if (r <= 0.0) return kNoLeaderGap;
  return IdmDesiredGap(p, v, 0.0) / std::sqrt(r);
}

double IdmEquilibriumSpeed(const IdmParameters& p, double gap_m) {
  if (gap_m <= p.min_gap_m) return 0.0;
  double lo = 0.0, hi = p.desired_speed_mps;  // s_e is increasing in v on [0, v0)
  while (hi - lo > 1e-10) {
    const double mid = 0.5 * (lo + hi);
    (IdmEquilibriumGap(p, mid) < gap_m ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace safelane
