// IDM, MOBIL and the lateral lane-change profile against hand-computed values.
#include <catch2/catch.hpp>
#include <cmath>

#include "safelane/traffic/idm.hpp"
#include "safelane/traffic/lateral_profile.hpp"
#include "safelane/traffic/mobil.hpp"
#include "safelane/traffic/random.hpp"
#include "support/finite_difference.hpp"

using namespace safelane;

namespace {
// Hand-computed values are typed with 9-10 digits: compare to 1e-9 relative.
constexpr double kHandTolerance = 1e-9;
// Bisection in IdmEquilibriumSpeed stops at 1e-10 m/s.
constexpr double kBisectionTolerance_mps = 1e-9;

IdmParameters Handy() {
  IdmParameters p;
  p.desired_speed_mps = 30.0;
  p.time_headway_s = 1.5;
  p.min_gap_m = 2.0;
  p.max_accel_mps2 = 1.0;
  p.comfortable_decel_mps2 = 1.5;
  p.exponent = 4.0;
  return p;
}
}  // namespace

TEST_CASE("IDM free-road acceleration is a (1 - (v/v0)^4)", "[unit][sim]") {
  const IdmParameters p = Handy();
  CHECK(IdmAcceleration(p, 15.0, kNoLeaderGap, 0.0) == Approx(0.9375).epsilon(kHandTolerance));  // 1 - 0.5^4
  CHECK(IdmAcceleration(p, 0.0, kNoLeaderGap, 0.0) == Approx(1.0).epsilon(kHandTolerance));
  CHECK(IdmAcceleration(p, 30.0, kNoLeaderGap, 0.0) == Approx(0.0).margin(kHandTolerance));
}

TEST_CASE("IDM interaction term and desired gap", "[unit][sim]") {
  const IdmParameters p = Handy();
  // Same speed: s* = 2 + 20 * 1.5 = 32; a = 1 - (2/3)^4 - (32/50)^2 = 0.392869136
  CHECK(IdmDesiredGap(p, 20.0, 0.0) == Approx(32.0).epsilon(kHandTolerance));
  CHECK(IdmAcceleration(p, 20.0, 50.0, 20.0) == Approx(0.3928691358).epsilon(kHandTolerance));
  // Approaching at 5 m/s: s* = 32 + 20 * 5 / (2 sqrt(1.5)) = 72.82482905
  CHECK(IdmDesiredGap(p, 20.0, 5.0) == Approx(72.82482905).epsilon(kHandTolerance));
  // A much faster leader: the dynamic part is clipped at 0, s* = s0.
  CHECK(IdmDesiredGap(p, 20.0, -30.0) == Approx(2.0).epsilon(kHandTolerance));
}

TEST_CASE("IDM equilibrium gap and speed are inverse and give zero acceleration", "[unit][sim]") {
  const IdmParameters p = Handy();
  // s_e(20) = 32 / sqrt(1 - (2/3)^4) = 35.72200356
  const double se = IdmEquilibriumGap(p, 20.0);
  CHECK(se == Approx(35.72200356).epsilon(kHandTolerance));
  CHECK(IdmAcceleration(p, 20.0, se, 20.0) == Approx(0.0).margin(1e-12));
  CHECK(IdmEquilibriumSpeed(p, se) == Approx(20.0).margin(kBisectionTolerance_mps));
  CHECK(std::isinf(IdmEquilibriumGap(p, 30.0)));
  CHECK(IdmEquilibriumSpeed(p, 1.0) == 0.0);  // below s0
}

TEST_CASE("IDM parameters are validated by name", "[unit][sim]") {
  IdmParameters p;
  p.time_headway_s = -1.0;
  CHECK_THROWS_WITH(p.Validate("driver"), Catch::Contains("driver.time_headway_s"));
}

TEST_CASE("MOBIL incentive and safety criteria", "[unit][sim]") {
  MobilParameters p;
  p.politeness = 0.5;
  p.threshold_mps2 = 0.2;
  p.safe_decel_mps2 = 4.0;
  MobilAccelerations a;
  a.self_now_mps2 = 0.1;
  a.self_after_mps2 = 1.0;
  a.new_follower_now_mps2 = 0.5;
  a.new_follower_after_mps2 = -0.5;
  a.old_follower_now_mps2 = -0.2;
  a.old_follower_after_mps2 = 0.3;
  // gain = 0.9 + 0.5 (-1.0 + 0.5) = 0.65; minus threshold 0.2 -> 0.45
  MobilDecision d = EvaluateMobil(p, a, LaneChangeDirection::kLeft);
  CHECK(d.incentive_mps2 == Approx(0.45).epsilon(kHandTolerance));
  CHECK(d.safe);
  CHECK(d.change());
  SECTION("unsafe when the new follower must brake harder than b_safe") {
    a.new_follower_after_mps2 = -4.5;
    d = EvaluateMobil(p, a, LaneChangeDirection::kLeft);
    CHECK_FALSE(d.safe);
    CHECK_FALSE(d.change());
    a.new_follower_after_mps2 = -4.0;  // exactly b_safe is still safe
    CHECK(EvaluateMobil(p, a, LaneChangeDirection::kLeft).safe);
  }
  SECTION("unsafe when the changer itself would have to brake harder than b_safe (project rule)") {
    a.self_now_mps2 = -9.0;
    a.self_after_mps2 = -5.0;  // a gain of 4 m/s^2, but into a gap that is already lost
    d = EvaluateMobil(p, a, LaneChangeDirection::kLeft);
    CHECK(d.beneficial);
    CHECK_FALSE(d.safe);
  }
  SECTION("a polite driver declines a change that costs the others more than it gains") {
    p.politeness = 1.0;
    a.new_follower_after_mps2 = -1.5;  // gain = 0.9 + (-2.0 + 0.5) = -0.6
    d = EvaluateMobil(p, a, LaneChangeDirection::kLeft);
    CHECK(d.incentive_mps2 == Approx(-0.8).epsilon(kHandTolerance));
    CHECK(d.safe);
    CHECK_FALSE(d.change());
  }
  SECTION("keep-right bias favours the right and penalises the left") {
    p.keep_right_bias_mps2 = 0.3;
    CHECK(EvaluateMobil(p, a, LaneChangeDirection::kRight).incentive_mps2 == Approx(0.75).epsilon(kHandTolerance));
    CHECK(EvaluateMobil(p, a, LaneChangeDirection::kLeft).incentive_mps2 == Approx(0.15).epsilon(kHandTolerance));
  }
}

TEST_CASE("Quintic lateral profile: boundary conditions and peak values", "[unit][sim]") {
  const LateralProfile lp{2.0, 4.0, 0.0, 3.75};
  CHECK(lp.Position(2.0) == 0.0);
  CHECK(lp.Position(6.0) == Approx(3.75).epsilon(kHandTolerance));
  CHECK(lp.Position(0.0) == 0.0);   // before the start
  CHECK(lp.Position(9.0) == 3.75);  // after the end
  CHECK(lp.Velocity(2.0) == 0.0);
  CHECK(lp.Velocity(6.0) == 0.0);
  CHECK(lp.Acceleration(2.0) == 0.0);
  CHECK(lp.Acceleration(6.0) == 0.0);
  CHECK(lp.Position(4.0) == Approx(1.875).epsilon(kHandTolerance));                 // symmetric
  CHECK(lp.Velocity(4.0) == Approx(1.875 * 3.75 / 4.0).epsilon(kHandTolerance));    // peak 1.875 D / T
  CHECK(lp.Acceleration(4.0) == Approx(0.0).margin(1e-12));
  // Peak lateral acceleration 10 sqrt(3) / 3 D / T^2 at s = 1/2 - sqrt(3)/6.
  const double s_peak = 0.5 - std::sqrt(3.0) / 6.0;
  CHECK(lp.Acceleration(2.0 + 4.0 * s_peak) == Approx(10.0 * std::sqrt(3.0) / 3.0 * 3.75 / 16.0).epsilon(kHandTolerance));
}

namespace {
double DerivativeError(const std::function<double(double)>& f, const std::function<double(double)>& df) {
  double worst = 0.0;
  for (double t = 2.05; t < 6.0; t += 0.1) {
    const double h = test::CentralStep(t);
    worst = std::max(worst, std::abs(df(t) - (f(t + h) - f(t - h)) / (2.0 * h)) / std::max(1.0, std::abs(df(t))));
  }
  return worst;
}
}  // namespace

TEST_CASE("Quintic lateral profile: velocity and acceleration are the derivatives", "[unit][sim]") {
  const LateralProfile lp{2.0, 4.0, 1.0, -2.75};
  CHECK(DerivativeError([&](double t) { return lp.Position(t); }, [&](double t) { return lp.Velocity(t); }) <
        test::kCentralDifferenceTolerance);
  CHECK(DerivativeError([&](double t) { return lp.Velocity(t); }, [&](double t) { return lp.Acceleration(t); }) <
        test::kCentralDifferenceTolerance);
}

TEST_CASE("The profile derivative check fails on a wrong derivative", "[unit][sim]") {
  const LateralProfile lp{2.0, 4.0, 1.0, -2.75};
  // A cubic-smoothstep velocity instead of the quintic's: wrong by O(0.1 m/s).
  auto wrong = [&](double t) {
    const double s = (t - 2.0) / 4.0;
    return (-3.75) / 4.0 * 6.0 * s * (1.0 - s);
  };
  CHECK(DerivativeError([&](double t) { return lp.Position(t); }, wrong) > 1e-3);
}

TEST_CASE("SimRandom is reproducible and within range", "[unit][sim]") {
  SimRandom a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) {
    const double u = a.Uniform(2.0, 3.0);
    CHECK(u == b.Uniform(2.0, 3.0));
    CHECK(u >= 2.0);
    CHECK(u < 3.0);
  }
  CHECK(a.NextU64() != c.NextU64());
  // Box-Muller mean and variance over 20000 draws: standard errors 0.007 and 0.01.
  SimRandom n(5);
  double s = 0.0, s2 = 0.0;
  const int count = 20000;
  for (int i = 0; i < count; ++i) {
    const double x = n.Normal();
    s += x;
    s2 += x * x;
  }
  CHECK(std::abs(s / count) < 0.03);
  CHECK(std::abs(s2 / count - 1.0) < 0.04);
  CHECK(SimRandom::Derive(1, 0) != SimRandom::Derive(1, 1));
}
