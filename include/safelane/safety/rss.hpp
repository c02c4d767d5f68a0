#pragma once
// RSS longitudinal safe distance (Shalev-Shwartz, Shammah, Shashua, "On a formal model of safe
// and scalable self-driving cars", arXiv:1708.06374, Definition 1), with body length added so it
// is a centre-to-centre distance like GippsSafeDistance (docs/safety.md):
//   d_RSS = [v_r rho + a rho^2 / 2 + (v_r + rho a)^2 / (2 b_min) - v_f^2 / (2 b_max)]_+
//           + (L_l + L_f) / 2 + d_0,
// v_r the rear (follower) speed, v_f the front (leader) speed.
#include <string>

#include "safelane/dynamics/scalar.hpp"
#include "safelane/core/fields.hpp"

namespace safelane {

/// Defaults: ad-rss-lib's longitudinal defaults (METHODS.md sec. 3, checked).
struct RssParameters {
  double response_time_s = 1.0;                 ///< rho
  double max_accel_during_response_mps2 = 3.5;  ///< a_max,accel of the follower during rho
  double follower_min_brake_mps2 = 4.0;         ///< b_min, the follower's guaranteed braking
  double leader_max_brake_mps2 = 8.0;           ///< b_max, the hardest the leader may brake
  double standstill_margin_m = 0.0;             ///< d_0 added between bumpers (RSS itself has none)
  void Validate(const std::string& prefix = "rss") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("response_time_s", s.response_time_s);
    v("max_accel_during_response_mps2", s.max_accel_during_response_mps2);
    v("follower_min_brake_mps2", s.follower_min_brake_mps2);
    v("leader_max_brake_mps2", s.leader_max_brake_mps2);
    v("standstill_margin_m", s.standstill_margin_m);
  }
};

/// Centre-to-centre RSS distance without the [.]_+ clamp (smooth in both speeds).
template <typename T>
T RssSafeDistanceUnbounded(const T& follower_speed_mps, const T& leader_speed_mps, double follower_length_m,
                           double leader_length_m, const RssParameters& p) {
  const double rho = p.response_time_s, a = p.max_accel_during_response_mps2;
  const T v_end = follower_speed_mps + rho * a;
  return follower_speed_mps * rho + 0.5 * a * rho * rho + v_end * v_end / (2.0 * p.follower_min_brake_mps2) -
         leader_speed_mps * leader_speed_mps / (2.0 * p.leader_max_brake_mps2) +
         0.5 * (leader_length_m + follower_length_m) + p.standstill_margin_m;
}

/// Centre-to-centre RSS distance, at least (L_l + L_f)/2 + d_0 (the [.]_+ of the definition).
template <typename T>
T RssSafeDistance(const T& follower_speed_mps, const T& leader_speed_mps, double follower_length_m,
                  double leader_length_m, const RssParameters& p) {
  const T d = RssSafeDistanceUnbounded(follower_speed_mps, leader_speed_mps, follower_length_m, leader_length_m, p);
  const double floor_m = 0.5 * (leader_length_m + follower_length_m) + p.standstill_margin_m;
  return ValueOf(d) > floor_m ? d : T(floor_m);
}

}  // namespace safelane
