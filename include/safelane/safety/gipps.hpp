#pragma once
// Gipps (1981) car following, with vehicle body length (docs/safety.md, METHODS.md sec. 3).
// P. G. Gipps, "A behavioural car-following model for computer simulation",
// Transportation Research Part B 15(2):105-111, 1981.
//
// Safe distance (positions at the vehicle centres), as used in lane-change papers and derived
// as the "minimum safety spacing" by Jula, Kosmatopoulos and Ioannou (IEEE TVT 49(6), 2000):
//   d_safe = v_f tau + v_f^2 / (2 |b_f|) - v_l^2 / (2 |b_hat_l|) + (L_l + L_f) / 2 + d_0,
// bounded below by (L_l + L_f) / 2 + d_0.
// Safe speed after the reaction time tau, Gipps' two branches (b_f = -|b_f|, b_hat = -|b_hat|):
//   free flow: v_f + 2.5 a tau (1 - v_f/V) sqrt(0.025 + v_f/V)
//   braking:   b_f tau + sqrt(b_f^2 tau^2 - b_f [2 (x_l - s_l - x_f) - v_f tau - v_l^2 / b_hat])
// with x_l - s_l - x_f replaced by the centre distance minus (L_l + L_f)/2 + d_0.
// Everything is templated on the scalar so the MPC uses it as a constraint with exact derivatives.
#include <algorithm>
#include <cmath>
#include <string>

#include "safelane/dynamics/scalar.hpp"
#include "safelane/core/fields.hpp"

namespace safelane {

struct GippsParameters {
  double reaction_time_s = 0.6;                  ///< tau; automated driving 0.5-1.0 s (METHODS.md sec. 3)
  double follower_max_decel_mps2 = 7.0;          ///< |b_f|; 6-8 m/s^2 on dry asphalt
  double leader_max_decel_estimate_mps2 = 7.0;   ///< |b_hat_l|, the follower's estimate of the leader's
  double standstill_margin_m = 2.0;              ///< d_0 between bumpers at standstill (2-5 m)
  void Validate(const std::string& prefix = "gipps") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("reaction_time_s", s.reaction_time_s);
    v("follower_max_decel_mps2", s.follower_max_decel_mps2);
    v("leader_max_decel_estimate_mps2", s.leader_max_decel_estimate_mps2);
    v("standstill_margin_m", s.standstill_margin_m);
  }
};

/// Parameters of Gipps' free-flow (acceleration) branch. Defaults: the means of Gipps' (1981)
/// simulation values, a ~ N(1.7, 0.3^2) m/s^2 and V ~ N(20, 3.2^2) m/s (METHODS.md sec. 3, recalled).
struct GippsFreeFlowParameters {
  double max_accel_mps2 = 1.7;      ///< a_n, the most the driver wishes to accelerate
  double desired_speed_mps = 20.0;  ///< V_n, the speed the driver wishes to travel at
  void Validate(const std::string& prefix = "gipps_free_flow") const;
};

/// Unbounded centre-to-centre Gipps distance (smooth in both speeds).
template <typename T>
T GippsSafeDistanceUnbounded(const T& follower_speed_mps, const T& leader_speed_mps, double follower_length_m,
                             double leader_length_m, const GippsParameters& p) {
  return follower_speed_mps * p.reaction_time_s +
         follower_speed_mps * follower_speed_mps / (2.0 * p.follower_max_decel_mps2) -
         leader_speed_mps * leader_speed_mps / (2.0 * p.leader_max_decel_estimate_mps2) +
         0.5 * (leader_length_m + follower_length_m) + p.standstill_margin_m;
}

/// The floor of the safe distance: bodies touching plus the standstill margin, (L_l + L_f)/2 + d_0.
inline double GippsSafeDistanceFloor(double follower_length_m, double leader_length_m, const GippsParameters& p) {
  return 0.5 * (leader_length_m + follower_length_m) + p.standstill_margin_m;
}

/// Centre-to-centre safe distance, at least GippsSafeDistanceFloor.
template <typename T>
T GippsSafeDistance(const T& follower_speed_mps, const T& leader_speed_mps, double follower_length_m,
                    double leader_length_m, const GippsParameters& p) {
  const T d = GippsSafeDistanceUnbounded(follower_speed_mps, leader_speed_mps, follower_length_m, leader_length_m, p);
  const double floor_m = GippsSafeDistanceFloor(follower_length_m, leader_length_m, p);
  return ValueOf(d) > floor_m ? d : T(floor_m);
}

/// Gipps' free-flow branch: the highest speed the follower wants after tau, whatever the leader.
template <typename T>
T GippsFreeFlowSpeed(const T& follower_speed_mps, double reaction_time_s, const GippsFreeFlowParameters& p) {
  using std::sqrt;
  const T r = follower_speed_mps / p.desired_speed_mps;
  return follower_speed_mps + 2.5 * p.max_accel_mps2 * reaction_time_s * (1.0 - r) * sqrt(0.025 + r);
}

/// Gipps' braking branch with body length: the highest speed after tau from which the follower can
/// still stop behind a leader that brakes at |b_hat|, for a centre-to-centre distance
/// `centre_distance_m`. Returns 0 when no speed is safe (the square root's argument is negative).
/// At centre distance d_safe + v_f tau / 2 it returns exactly v_f: d_safe is Gipps' braking
/// condition without his extra safety margin of tau/2 (docs/safety.md).
template <typename T>
T GippsBrakingSpeed(const T& follower_speed_mps, const T& leader_speed_mps, const T& centre_distance_m,
                    double follower_length_m, double leader_length_m, const GippsParameters& p) {
  using std::sqrt;
  const double b = p.follower_max_decel_mps2, b_hat = p.leader_max_decel_estimate_mps2, tau = p.reaction_time_s;
  const T gap = centre_distance_m - (0.5 * (leader_length_m + follower_length_m) + p.standstill_margin_m);
  const T disc = b * b * tau * tau +
                 b * (2.0 * gap - follower_speed_mps * tau + leader_speed_mps * leader_speed_mps / b_hat);
  if (ValueOf(disc) <= 0.0) return T(0.0);
  const T v = -b * tau + sqrt(disc);
  return ValueOf(v) > 0.0 ? v : T(0.0);
}

/// Gipps' safe speed: the smaller of the free-flow and the braking branch.
template <typename T>
T GippsSafeSpeed(const T& follower_speed_mps, const T& leader_speed_mps, const T& centre_distance_m,
                 double follower_length_m, double leader_length_m, const GippsParameters& p,
                 const GippsFreeFlowParameters& free_flow) {
  const T v_free = GippsFreeFlowSpeed(follower_speed_mps, p.reaction_time_s, free_flow);
  const T v_brake =
      GippsBrakingSpeed(follower_speed_mps, leader_speed_mps, centre_distance_m, follower_length_m, leader_length_m, p);
  return ValueOf(v_free) < ValueOf(v_brake) ? v_free : v_brake;
}

}  // namespace safelane
