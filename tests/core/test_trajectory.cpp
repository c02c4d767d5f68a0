#include <catch2/catch.hpp>
#include <cmath>
#include <stdexcept>

#include "safelane/core/math.hpp"
#include "safelane/core/trajectory.hpp"

using namespace safelane;

TEST_CASE("trajectory interpolates linearly and extrapolates at constant velocity", "[unit][core]") {
  Trajectory tr;
  tr.Append({0.0, 0.0, 0.0, 0.0, 10.0, 0.0});
  tr.Append({1.0, 10.0, 1.0, 0.0, 12.0, 2.0});
  const TrajectoryPoint mid = tr.Sample(0.25);
  CHECK(mid.x_m == Approx(2.5));
  CHECK(mid.y_m == Approx(0.25));
  CHECK(mid.speed_mps == Approx(10.5));
  CHECK(mid.accel_mps2 == Approx(0.5));
  const TrajectoryPoint after = tr.Sample(3.0);  // 2 s past the end at 12 m/s, heading 0
  CHECK(after.x_m == Approx(34.0));
  CHECK(after.y_m == Approx(1.0));
  CHECK(after.accel_mps2 == 0.0);
  const TrajectoryPoint before = tr.Sample(-1.0);
  CHECK(before.x_m == Approx(-10.0));
}

TEST_CASE("heading interpolates along the shorter arc", "[unit][core]") {
  Trajectory tr({{0.0, 0, 0, kPi - 0.1, 1, 0}, {1.0, 0, 0, -kPi + 0.1, 1, 0}});
  CHECK(std::abs(WrapAngle(tr.Sample(0.5).heading_rad - kPi)) < 1e-12);
}

TEST_CASE("trajectory rejects non-increasing or non-finite samples", "[unit][core]") {
  Trajectory tr;
  tr.Append({1.0, 0, 0, 0, 0, 0});
  CHECK_THROWS(tr.Append({1.0, 1, 0, 0, 0, 0}));
  CHECK_THROWS(tr.Append({0.5, 1, 0, 0, 0, 0}));
  CHECK_THROWS(tr.Append({2.0, NAN, 0, 0, 0, 0}));
  CHECK(tr.size() == 1);
  CHECK_THROWS(Trajectory().Sample(0.0));
}

TEST_CASE("WrapAngle maps every angle into the half-open interval from -pi to pi", "[unit][core]") {
  CHECK(WrapAngle(kPi) == Approx(kPi));
  CHECK(WrapAngle(-kPi) == Approx(kPi));
  CHECK(WrapAngle(3 * kPi / 2) == Approx(-kPi / 2));
  CHECK(WrapAngle(0.3) == Approx(0.3));
}

TEST_CASE("ConstantSpeedTrack samples x0 + v t along the road and extrapolates beyond", "[unit][core]") {
  const VehicleGeometry truck{12.0, 2.55};
  // Step, speed and positions exact in binary, so the samples are checked with ==.
  const VehicleTrack t = ConstantSpeedTrack(4, -10.0, 3.75, 25.0, truck, 1.75, 0.5);
  CHECK(t.id == 4);
  CHECK(t.geometry.length_m == 12.0);
  REQUIRE(t.trajectory.size() == 5);  // t = 0, 0.5, 1, 1.5, 2: ceil(1.75 / 0.5) + 1 samples
  for (std::size_t k = 0; k < t.trajectory.size(); ++k) {
    const TrajectoryPoint& p = t.trajectory[k];
    CHECK(p.t_s == 0.5 * k);
    CHECK(p.x_m == -10.0 + 12.5 * k);
    CHECK(p.y_m == 3.75);
    CHECK(p.heading_rad == 0.0);
    CHECK(p.speed_mps == 25.0);
    CHECK(p.accel_mps2 == 0.0);
  }
  CHECK(t.trajectory.Sample(0.25).x_m == -3.75);  // interpolated
  CHECK(t.trajectory.Sample(6.0).x_m == 140.0);   // extrapolated at the same velocity
  // Defaults: two samples, at 0 and 60 s.
  const VehicleTrack d = ConstantSpeedTrack(1, 30.0, 0.0, 22.0);
  REQUIRE(d.trajectory.size() == 2);
  CHECK(d.trajectory[1].t_s == 60.0);
  CHECK(d.trajectory[1].x_m == 30.0 + 22.0 * 60.0);
  CHECK(d.geometry.length_m == VehicleGeometry{}.length_m);
  // Even a zero horizon gives a trajectory with a velocity.
  CHECK(ConstantSpeedTrack(1, 0.0, 0.0, 10.0, {}, 0.0, 0.1).trajectory.size() == 2);
  CHECK_THROWS_AS(ConstantSpeedTrack(1, 0.0, 0.0, 10.0, {}, 5.0, 0.0), std::invalid_argument);
  CHECK_THROWS_AS(ConstantSpeedTrack(1, 0.0, 0.0, 10.0, {}, -1.0, 0.1), std::invalid_argument);
}
