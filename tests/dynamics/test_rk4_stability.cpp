#include <catch2/catch.hpp>
#include <cmath>
#include <complex>

#include "safelane/dynamics/dynamic_bicycle.hpp"
#include "safelane/dynamics/kinematic_bicycle.hpp"
#include "safelane/dynamics/rk4.hpp"
#include "safelane/dynamics/rk4_stability.hpp"

using namespace safelane;

namespace {
struct Linear {  // x' = lambda x
  static constexpr int kStates = 1, kInputs = 1;
  template <typename T>
  using State = Eigen::Matrix<T, 1, 1>;
  template <typename T>
  using Input = Eigen::Matrix<T, 1, 1>;
  double lambda = -7.0;
  template <typename T>
  State<T> Derivative(const State<T>& x, const Input<T>&) const { return lambda * x; }
};
}  // namespace

TEST_CASE("RK4's stability function: one step on x' = lambda x, and the real stability limit", "[unit][dynamics]") {
  // One RK4 step on the linear test equation is exactly R(h lambda) x0.
  const Linear m;
  Eigen::Matrix<double, 1, 1> x, u;
  x << 1.0;
  u << 0.0;
  const double h = 0.3;
  CHECK(Rk4Step<Linear, double>(m, x, u, h)(0) == Approx(Rk4StabilityFunction(h * m.lambda).real()).epsilon(1e-14));
  // The real interval of absolute stability ends at -2.7853 (Hairer & Wanner II, fig. IV.2.1).
  CHECK(std::abs(Rk4StabilityFunction(-2.78)) < 1.0);
  CHECK(std::abs(Rk4StabilityFunction(-2.79)) > 1.0);
  const Rk4StabilityCheck c = StraightDrivingRk4Stability(m, 0, h, 0.0, 1.0, 0.5);
  CHECK(c.max_amplification == Approx(std::abs(Rk4StabilityFunction(h * m.lambda))).epsilon(1e-14));
}

TEST_CASE("the dynamic bicycle's lateral eigenvalues match the linear bicycle in closed form", "[unit][dynamics]") {
  const VehicleParameters p = VehicleParameters::Bmw320i();
  const DynamicBicycle model(p);
  for (double v : {5.0, 25.0}) {
    // Rajamani (2012), eq. 2.31 with the axle cornering stiffnesses, states (v_y, r).
    const double cf = p.front_cornering_stiffness_Nprad(), cr = p.rear_cornering_stiffness_Nprad();
    const double lf = p.cg_to_front_axle_m, lr = p.cg_to_rear_axle_m, m = p.mass_kg, iz = p.yaw_inertia_kgm2;
    Eigen::Matrix2d a;
    a << -(cf + cr) / (m * v), -(cf * lf - cr * lr) / (m * v) - v,
        -(cf * lf - cr * lr) / (iz * v), -(cf * lf * lf + cr * lr * lr) / (iz * v);
    const Eigen::Vector2cd expected = a.eigenvalues();
    const Rk4StabilityCheck c = StraightDrivingRk4Stability(model, DynamicBicycle::kVx, 0.1, v, v, 1.0);
    double want = 0.0;
    for (int i = 0; i < 2; ++i) want = std::max(want, std::abs(Rk4StabilityFunction(0.1 * expected(i))));
    CHECK(c.max_amplification == Approx(want).epsilon(1e-9));
  }
}

TEST_CASE("a 0.1 s RK4 step is unstable for the dynamic bicycle at low speed and stable with the MPC's blend",
          "[unit][dynamics]") {
  const VehicleParameters p = VehicleParameters::Bmw320i();
  const DynamicBicycle plant_model(p);  // blend 1-3 m/s
  // Lateral mode about -(C_f + C_r) / (m v): beyond the limit 2.785 / 0.1 s below 7.7 m/s.
  CHECK(StraightDrivingRk4Stability(plant_model, DynamicBicycle::kVx, 0.1, 8.0, 60.0, 0.1).stable());
  const Rk4StabilityCheck low = StraightDrivingRk4Stability(plant_model, DynamicBicycle::kVx, 0.1, 0.0, 60.0, 0.1);
  CHECK_FALSE(low.stable());
  CHECK(low.worst_speed_mps > 1.0);
  CHECK(low.worst_speed_mps < 7.7);
  CHECK(StraightDrivingRk4Stability(plant_model, DynamicBicycle::kVx, 0.1 / 3, 0.0, 60.0, 0.1).stable());
  DynamicBicycleOptions mpc;
  mpc.blend_speed_low_mps = 3.0;
  mpc.blend_speed_high_mps = 10.0;
  const Rk4StabilityCheck blended =
      StraightDrivingRk4Stability(DynamicBicycle(p, mpc), DynamicBicycle::kVx, 0.1, 0.0, 60.0, 0.1);
  CHECK(blended.stable());
  CHECK(blended.max_amplification < 0.75);  // 0.70 at 60 m/s, where the mode decays slowly (exp(h lambda) = 0.70)
  // The kinematic model has no decaying mode in straight driving.
  CHECK(StraightDrivingRk4Stability(KinematicBicycle(p), KinematicBicycle::kV, 0.1, 0.0, 60.0, 0.1).max_amplification == 0.0);
}
