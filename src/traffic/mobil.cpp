#include "safelane/traffic/mobil.hpp"

#include "safelane/core/error.hpp"

namespace safelane {

void MobilParameters::Validate(const std::string& prefix) const {
  detail::RequireInRange(politeness, -1.0, 2.0, prefix + ".politeness");
  detail::RequireInRange(threshold_mps2, 0.0, 5.0, prefix + ".threshold_mps2");
  detail::RequireInRange(safe_decel_mps2, 0.5, 12.0, prefix + ".safe_decel_mps2");
  detail::RequireInRange(keep_right_bias_mps2, 0.0, 5.0, prefix + ".keep_right_bias_mps2");
}

MobilDecision EvaluateMobil(const MobilParameters& p, const MobilAccelerations& a, LaneChangeDirection direction) {
  MobilDecision d;
  // Kesting et al.: the new follower's braking. Project addition: the changer's own braking in
  // the new gap is bounded by the same b_safe (else MOBIL may pick a gap that is already lost).
  d.safe = a.new_follower_after_mps2 >= -p.safe_decel_mps2 && a.self_after_mps2 >= -p.safe_decel_mps2;
  const double gain = a.self_after_mps2 - a.self_now_mps2 +
                      p.politeness * ((a.new_follower_after_mps2 - a.new_follower_now_mps2) +
                                      (a.old_follower_after_mps2 - a.old_follower_now_mps2));
  const double bias = direction == LaneChangeDirection::kRight ? p.keep_right_bias_mps2 : -p.keep_right_bias_mps2;
  d.incentive_mps2 = gain + bias - p.threshold_mps2;
  d.beneficial = d.incentive_mps2 > 0.0;
  return d;
}

}  // namespace safelane
