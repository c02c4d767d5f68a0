// A program outside the safelane tree, built against the installed package: integrates the
// kinematic bicycle model with CVODE (checked against the closed form), computes the Gipps safe
// distance with body length of two cars, and reads a configuration section from JSON text, as a
// program of your own would do with a file (LoadConfigFile).
// Prints the three results and "consumer ok, safelane <version>"; exits 1 on a wrong result.
#include <cmath>
#include <iostream>
#include <safelane/core/version.hpp>
#include <safelane/dynamics/cvode_integrator.hpp>
#include <safelane/dynamics/kinematic_bicycle.hpp>
#include <safelane/safety/gipps.hpp>
#include <safelane/experiment/config.hpp>

int main() {
  using namespace safelane;
  const KinematicBicycle model(VehicleParameters::Bmw320i());
  KinematicBicycle::State<double> x(0, 0, 0, 20.0);
  const KinematicBicycle::Input<double> u(0.0, 1.0);
  const auto res = IntegrateModel(model, x, u, 2.0);
  // constant acceleration from 20 m/s: x = 20 t + t^2/2 = 42 m at t = 2 s
  if (!res.ok || std::abs(x(0) - 42.0) > 1e-6) {
    std::cerr << "unexpected result: " << x.transpose() << " " << res.message << "\n";
    return 1;
  }
  std::cout << "kinematic bicycle after 2 s at 1 m/s^2 from 20 m/s: x = " << x(0) << " m\n";

  // Gipps safe distance (centre to centre) of a car following another, both at 25 m/s.
  GippsParameters gipps;
  const ConfigFile cfg = ParseConfigText(R"({"gipps": {"reaction_time_s": 1.0}})", "inline");
  LoadConfigSection(cfg, "gipps", gipps);  // the other fields keep their defaults
  const double length = VehicleParameters::Bmw320i().geometry.length_m;
  const double d = GippsSafeDistance(25.0, 25.0, length, length, gipps);
  std::cout << "Gipps safe distance at 25 m/s, tau = " << gipps.reaction_time_s << " s: " << d << " m\n";
  if (!(d > 25.0)) return 1;  // at least v tau (plus body length and margin)

  std::cout << "consumer ok, safelane " << GetBuildInfo().version << "\n";
  return 0;
}
