#pragma once
// Dynamic single-track model (Rajamani 2012, sec. 2.3; METHODS.md sec. 5), state
// x = [X, Y, psi, v_x, v_y, r], input u = [delta, a]:
//   X' = v_x cos psi - v_y sin psi,   Y' = v_x sin psi + v_y cos psi,   psi' = r
//   v_x' = a + r v_y,   v_y' = (F_yf cos delta + F_yr) / m - r v_x,
//   r' = (l_f F_yf cos delta - l_r F_yr) / I_z,
//   alpha_f = delta - atan((v_y + l_f r) / v_x),   alpha_r = -atan((v_y - l_r r) / v_x).
// The slip angles are singular at v_x = 0, so below blend_speed_high the model is blended
// (C1 smoothstep in v_x) with a kinematic model in the same states, as CommonRoad's single-track
// model switches to its kinematic one at low speed: there v_y and r relax with time constant
// kinematic_relaxation_time_s to their kinematic values v_x tan(beta) and v_x tan(delta) / L.
// At standstill a braking command holds the car (v_x' = 0 for v_x <= 0 and a < 0), so an
// emergency stop does not turn into reversing.
#include <Eigen/Core>
#include <cmath>
#include <string>

#include "safelane/dynamics/scalar.hpp"
#include "safelane/dynamics/tyre.hpp"
#include "safelane/dynamics/vehicle_parameters.hpp"
#include "safelane/core/fields.hpp"

namespace safelane {

struct DynamicBicycleOptions {
  TyreModel tyre_model = TyreModel::kPacejka;
  double blend_speed_low_mps = 1.0;          ///< purely kinematic below (project choice)
  double blend_speed_high_mps = 3.0;         ///< purely dynamic above (project choice)
  double kinematic_relaxation_time_s = 0.1;  ///< v_y, r lag at low speed; RK4-stable for dt <= 0.27 s
  void Validate(const std::string& prefix = "dynamic_bicycle") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v.Enum("tyre_model", s.tyre_model,
           FieldEnumNames<TyreModel>{{"linear", TyreModel::kLinear}, {"fiala", TyreModel::kFiala}, {"pacejka", TyreModel::kPacejka}});
    v("blend_speed_low_mps", s.blend_speed_low_mps);
    v("blend_speed_high_mps", s.blend_speed_high_mps);
    v("kinematic_relaxation_time_s", s.kinematic_relaxation_time_s);
  }
};

class DynamicBicycle {
 public:
  static constexpr int kStates = 6;
  static constexpr int kInputs = 2;
  enum StateIndex { kX = 0, kY = 1, kPsi = 2, kVx = 3, kVy = 4, kR = 5 };
  enum InputIndex { kSteering = 0, kAccel = 1 };
  template <typename T>
  using State = Eigen::Matrix<T, kStates, 1>;
  template <typename T>
  using Input = Eigen::Matrix<T, kInputs, 1>;

  explicit DynamicBicycle(const VehicleParameters& params = VehicleParameters::Bmw320i(),
                          const DynamicBicycleOptions& options = {});

  const VehicleParameters& parameters() const { return p_; }
  const DynamicBicycleOptions& options() const { return opt_; }

  template <typename T>
  State<T> Derivative(const State<T>& x, const Input<T>& u) const {
    using std::cos;
    using std::sin;
    using std::tan;
    const T& psi = x(kPsi);
    const T& vx = x(kVx);
    const T& vy = x(kVy);
    const T& r = x(kR);
    const T& delta = u(kSteering);
    T accel = u(kAccel);
    if (ValueOf(vx) <= 0.0 && ValueOf(accel) < 0.0) accel = T(0.0);

    State<T> dx;
    if (IsConstantZero(psi)) {
      // Heading exactly 0: no rotation (the MPC's derivative pass starts every step there, and
      // on its AD scalar the rotation is, by operation count, a third of this function). The same
      // result bit for bit.
      dx(kX) = vx;
      dx(kY) = vy;
    } else {
      const T cos_psi = cos(psi), sin_psi = sin(psi);
      dx(kX) = vx * cos_psi - vy * sin_psi;
      dx(kY) = vx * sin_psi + vy * cos_psi;
    }
    dx(kPsi) = r;

    // The blend weight; above the blend (the usual case) a constant 1 without AD operations.
    const double span_mps = opt_.blend_speed_high_mps - opt_.blend_speed_low_mps;
    const bool above_blend = ValueOf(vx) >= opt_.blend_speed_high_mps;
    const T lambda = above_blend ? T(1.0) : SmoothStep(T((vx - opt_.blend_speed_low_mps) / span_mps));
    const double lam = ValueOf(lambda);
    T vx_dot_dyn(0.0), vy_dot_dyn(0.0), r_dot_dyn(0.0);
    if (lam > 0.0) {
      const T alpha_f = delta - Atan(T((vy + p_.cg_to_front_axle_m * r) / vx));
      const T alpha_r = -Atan(T((vy - p_.cg_to_rear_axle_m * r) / vx));
      const T fyf = LateralTyreForce(opt_.tyre_model, alpha_f, fz_front_, p_.front_tyre);
      const T fyr = LateralTyreForce(opt_.tyre_model, alpha_r, fz_rear_, p_.rear_tyre);
      const T fyf_body = fyf * cos(delta);  // the front force's component across the body
      vx_dot_dyn = accel + r * vy;
      vy_dot_dyn = (fyf_body + fyr) / p_.mass_kg - r * vx;
      r_dot_dyn = (p_.cg_to_front_axle_m * fyf_body - p_.cg_to_rear_axle_m * fyr) / p_.yaw_inertia_kgm2;
    }
    if (lam >= 1.0) {
      dx(kVx) = vx_dot_dyn;
      dx(kVy) = vy_dot_dyn;
      dx(kR) = r_dot_dyn;
      return dx;
    }
    const T tan_delta = tan(delta);
    const T vy_kin = vx * (p_.cg_to_rear_axle_m / p_.wheelbase_m()) * tan_delta;
    const T r_kin = vx * tan_delta / p_.wheelbase_m();
    const double inv_tau = 1.0 / opt_.kinematic_relaxation_time_s;
    const T one_minus = 1.0 - lambda;
    dx(kVx) = lambda * vx_dot_dyn + one_minus * accel;
    dx(kVy) = lambda * vy_dot_dyn + one_minus * (vy_kin - vy) * inv_tau;
    dx(kR) = lambda * r_dot_dyn + one_minus * (r_kin - r) * inv_tau;
    return dx;
  }

 private:
  VehicleParameters p_;
  DynamicBicycleOptions opt_;
  double fz_front_;
  double fz_rear_;
};

}  // namespace safelane
