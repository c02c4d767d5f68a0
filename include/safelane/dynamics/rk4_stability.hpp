#pragma once
// Linear stability of the RK4 discretisation (rk4.hpp) of a vehicle model in straight driving.
// The dynamic bicycle's lateral mode is stiff at low speed: its eigenvalues are about
// -(C_f + C_r) / (m v_x) (Rajamani, Vehicle Dynamics and Control, 2nd ed., sec. 2.3), -43 1/s at
// 5 m/s for the BMW 320i. One RK4 step of h is stable for a real eigenvalue only while
// |R(h lambda)| < 1, i.e. h |lambda| < 2.785, so a 0.1 s step diverges below about 7.7 m/s: a
// prediction model that amplifies every small lateral error turns the MPC's NLP into one Ipopt
// needs hundreds of iterations for (docs/mpc.md, "Low speed").
#include <Eigen/Eigenvalues>
#include <complex>
#include <stdexcept>

#include "safelane/dynamics/jacobian.hpp"

namespace safelane {

/// RK4's stability function R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 (Hairer & Wanner, Solving
/// Ordinary Differential Equations II, sec. IV.2): x_{k+1} = R(h lambda) x_k on x' = lambda x.
inline std::complex<double> Rk4StabilityFunction(std::complex<double> z) {
  return 1.0 + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)));
}

struct Rk4StabilityCheck {
  double max_amplification = 0.0;  ///< max |R(h lambda)| over the decaying modes and speeds checked
  double worst_speed_mps = 0.0;    ///< speed of that maximum
  bool stable() const { return max_amplification < 1.0; }
};

/// Worst RK4 amplification of `model` with step `step_s`, linearised in straight driving (state 0
/// but the speed state `speed_index`, inputs 0) at speeds min..max in steps of `speed_step_mps`.
/// Only the decaying modes (Re lambda < 0) count: the neutral ones (position, heading, speed) have
/// R(0) = 1 exactly, and growing modes are the model's own, not the discretisation's.
template <typename Model>
Rk4StabilityCheck StraightDrivingRk4Stability(const Model& model, int speed_index, double step_s, double min_speed_mps,
                                              double max_speed_mps, double speed_step_mps) {
  if (!(step_s > 0.0) || !(speed_step_mps > 0.0) || !(min_speed_mps <= max_speed_mps))
    throw std::invalid_argument("StraightDrivingRk4Stability: needs step_s > 0, speed_step_mps > 0, min <= max");
  constexpr double kDecaying = -1e-9;  // 1/s: below, a mode decays (neutral modes come out as +-1e-15)
  Rk4StabilityCheck out;
  const int n = static_cast<int>((max_speed_mps - min_speed_mps) / speed_step_mps + 0.5);
  for (int i = 0; i <= n; ++i) {
    const double v = min_speed_mps + i * speed_step_mps;
    Eigen::Matrix<double, Model::kStates, 1> x = Eigen::Matrix<double, Model::kStates, 1>::Zero();
    x(speed_index) = v;
    const Eigen::Matrix<double, Model::kInputs, 1> u = Eigen::Matrix<double, Model::kInputs, 1>::Zero();
    const Eigen::Matrix<double, Model::kStates, Model::kStates> A = Linearize(model, x, u).A;
    const Eigen::EigenSolver<Eigen::Matrix<double, Model::kStates, Model::kStates>> es(A, false);
    for (int k = 0; k < Model::kStates; ++k) {
      const std::complex<double> lambda = es.eigenvalues()(k);
      if (lambda.real() >= kDecaying) continue;
      const double amp = std::abs(Rk4StabilityFunction(step_s * lambda));
      if (amp > out.max_amplification) {
        out.max_amplification = amp;
        out.worst_speed_mps = v;
      }
    }
  }
  return out;
}

}  // namespace safelane
