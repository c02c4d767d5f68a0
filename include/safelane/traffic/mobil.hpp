#pragma once
// MOBIL lane-change model ("Minimizing Overall Braking Induced by Lane changes"; Kesting,
// Treiber, Helbing, "General lane-changing model MOBIL for car-following models", Transportation
// Research Record 1999:86-94, 2007). With c the changing driver, n its new follower (target
// lane) and o its old follower (current lane), a the accelerations now and a~ after the change:
//   safety:     a~_n >= -b_safe   (and, a project addition, a~_c >= -b_safe: the changer itself
//               must not need to brake harder than b_safe in the new gap)
//   incentive:  a~_c - a_c + p [(a~_n - a_n) + (a~_o - a_o)] > Delta a_th  (+/- bias, below)
// The keep-right bias is the simple form of Treiber's MOBIL description: +bias for a change to
// the right, -bias to the left (0 = symmetric, US-style rules, the default here).
#include <string>

namespace safelane {

struct MobilParameters {
  double politeness = 0.3;             ///< p; "realistic" 0 ... 0.5 (Treiber's MOBIL page)
  double threshold_mps2 = 0.2;         ///< Delta a_th (Treiber's MOBIL page: 0.2 m/s^2)
  double safe_decel_mps2 = 4.0;        ///< b_safe (Treiber's MOBIL page: 4 m/s^2)
  double keep_right_bias_mps2 = 0.0;   ///< Delta b; Treiber's page: 0.2 m/s^2 for European rules
  void Validate(const std::string& prefix = "mobil") const;
};

enum class LaneChangeDirection { kLeft, kRight };

/// The six accelerations MOBIL compares. A missing follower contributes 0 to both of its terms.
struct MobilAccelerations {
  double self_now_mps2 = 0.0;
  double self_after_mps2 = 0.0;
  double new_follower_now_mps2 = 0.0;
  double new_follower_after_mps2 = 0.0;
  double old_follower_now_mps2 = 0.0;
  double old_follower_after_mps2 = 0.0;
};

struct MobilDecision {
  bool safe = false;
  bool beneficial = false;
  double incentive_mps2 = 0.0;  ///< left side of the incentive criterion minus the threshold, bias included
  bool change() const { return safe && beneficial; }
};

MobilDecision EvaluateMobil(const MobilParameters& p, const MobilAccelerations& a, LaneChangeDirection direction);

}  // namespace safelane
