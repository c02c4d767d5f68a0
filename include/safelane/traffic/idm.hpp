#pragma once
// Intelligent Driver Model (Treiber, Hennecke, Helbing, "Congested traffic states in empirical
// observations and microscopic simulations", Phys. Rev. E 62(2):1805-1824, 2000):
//   a_IDM = a [1 - (v / v0)^delta - (s*(v, dv) / s)^2],
//   s*(v, dv) = s0 + max(0, v T + v dv / (2 sqrt(a b))),   dv = v - v_leader,
// with s the bumper-to-bumper gap. The max(0, .) keeps s* >= s0 when the leader is much faster
// (Treiber & Kesting, Traffic Flow Dynamics, Springer 2013, sec. 11.3). Without a leader the
// interaction term is absent (free road). Equilibrium (dv = 0, a = 0):
//   s_e(v) = s*(v, 0) / sqrt(1 - (v / v0)^delta).
#include <limits>
#include <string>

namespace safelane {

struct IdmParameters {
  double desired_speed_mps = 33.3;       ///< v0; 120 km/h (Treiber et al. 2000)
  double time_headway_s = 1.5;           ///< T (Treiber's MOBIL page / book: 1.5 s; 2000 paper 1.6 s)
  double min_gap_m = 2.0;                ///< s0, bumper to bumper at standstill
  double max_accel_mps2 = 1.0;           ///< a
  double comfortable_decel_mps2 = 1.5;   ///< b
  double exponent = 4.0;                 ///< delta
  void Validate(const std::string& prefix = "idm") const;
};

constexpr double kNoLeaderGap = std::numeric_limits<double>::infinity();

/// s*(v, dv) with dv = v - leader speed.
double IdmDesiredGap(const IdmParameters& p, double speed_mps, double approach_speed_mps);
/// a [1 - (v/v0)^delta]: the free-road acceleration.
double IdmFreeAcceleration(const IdmParameters& p, double speed_mps);
/// The IDM acceleration behind a leader at bumper-to-bumper gap `gap_m` (kNoLeaderGap = free
/// road). Gaps below 1 cm are treated as 1 cm (the model's interaction term is singular at 0);
/// callers clamp the result to the vehicle's limits.
double IdmAcceleration(const IdmParameters& p, double speed_mps, double gap_m, double leader_speed_mps);
/// s_e(v); infinite for v >= v0.
double IdmEquilibriumGap(const IdmParameters& p, double speed_mps);
/// The speed v in [0, v0) with s_e(v) = gap (bisection to 1e-10 m/s).
double IdmEquilibriumSpeed(const IdmParameters& p, double gap_m);

}  // namespace safelane
