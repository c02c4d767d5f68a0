// `safelane plant`: open-loop simulation of the vehicle models under a lane-change steering
// pulse followed by an emergency stop, integrated with CVODE. Writes a CSV time series and a
// JSON summary with the build and run provenance.
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "safelane/core/error.hpp"
#include "safelane/core/io.hpp"
#include "safelane/core/math.hpp"
#include "safelane/core/state.hpp"
#include "safelane/core/version.hpp"
#include "safelane/dynamics/dynamic_bicycle.hpp"
#include "safelane/dynamics/kinematic_bicycle.hpp"
#include "safelane/dynamics/open_loop.hpp"
#include "experiment/config_json.hpp"

namespace safelane::cli {

namespace {

struct PlantOptions {
  std::string out_dir = "results/plant";
  double speed_mps = 25.0;
  double steer_amplitude_rad = 0.006;  // about one 3.75 m lane at 25 m/s
  double steer_period_s = 4.0;
  double brake_start_s = 8.0;
  double brake_decel_mps2 = 8.0;
  double duration_s = 14.0;
  double dt_s = 0.01;
  std::string tyre = "pacejka";
  bool quiet = false;
  VehicleParameters vehicle = VehicleParameters::Bmw320i();  ///< --config's "vehicle" section
  std::shared_ptr<ConfigState> config;
};

// A full sine period of steering (left then right: one lane change), then hard braking.
ControlInput Manoeuvre(const PlantOptions& o, double t) {
  ControlInput u;
  if (t < o.steer_period_s) u.steering_rad = o.steer_amplitude_rad * std::sin(2.0 * kPi * t / o.steer_period_s);
  if (t >= o.brake_start_s) u.accel_mps2 = -o.brake_decel_mps2;
  return u;
}

int RunPlant(const PlantOptions& o) {
  if (o.config) o.config->Check();
  detail::RequirePositive(o.speed_mps, "--speed");
  detail::RequirePositive(o.duration_s, "--duration");
  detail::RequireInRange(o.dt_s, 1e-4, 1.0, "--dt");
  detail::RequireInRange(o.brake_decel_mps2, 0.0, 12.0, "--brake");
  // Every sample is kept in memory and written: bound the count (1e6 samples is ~200 MB of CSV).
  if (o.duration_s / o.dt_s > 1e6)
    throw InvalidParameter("--duration", "--duration / --dt must be at most 1e6 steps, got " + std::to_string(o.duration_s / o.dt_s));
  const VehicleParameters& params = o.vehicle;  // validated by LoadConfigSection when --config set it
  DynamicBicycleOptions dyn_opt;
  dyn_opt.tyre_model = TyreModelFromString(o.tyre);
  const DynamicBicycle dynamic(params, dyn_opt);
  const KinematicBicycle kinematic(params);

  DynamicBicycle::State<double> xd;
  xd << 0, 0, 0, o.speed_mps, 0, 0;
  KinematicBicycle::State<double> xk;
  xk << 0, 0, 0, o.speed_mps;
  auto ud = [&](double t) {
    const ControlInput c = Manoeuvre(o, t);
    return DynamicBicycle::Input<double>(c.steering_rad, c.accel_mps2);
  };
  auto uk = [&](double t) {
    const ControlInput c = Manoeuvre(o, t);
    return KinematicBicycle::Input<double>(c.steering_rad, c.accel_mps2);
  };
  const OpenLoopResult rd = SimulateOpenLoop<DynamicBicycle>(dynamic, xd, ud, o.duration_s, o.dt_s);
  const OpenLoopResult rk = SimulateOpenLoop<KinematicBicycle>(kinematic, xk, uk, o.duration_s, o.dt_s);
  if (!rd.last.ok || !rk.last.ok)
    throw std::runtime_error("integration failed: " + (rd.last.ok ? rk.last.message : rd.last.message));

  std::filesystem::create_directories(o.out_dir);
  const std::string csv = o.out_dir + "/plant.csv";
  double max_lat_acc = 0, max_dev = 0, stop_time = -1, stop_x = 0;
  WriteFileAtomically(csv, [&](std::ostream& os) {
    os << "t_s,steering_rad,accel_mps2,dyn_x_m,dyn_y_m,dyn_psi_rad,dyn_vx_mps,dyn_vy_mps,dyn_r_radps,"
          "kin_x_m,kin_y_m,kin_psi_rad,kin_v_mps,dyn_lat_acc_mps2\n";
    os << std::setprecision(10);
    for (std::size_t i = 0; i < rd.samples.size() && i < rk.samples.size(); ++i) {
      const auto& d = rd.samples[i];
      const auto& k = rk.samples[i];
      // lateral acceleration in the body frame: v_y' + r v_x
      const auto f = dynamic.Derivative<double>(DynamicBicycle::State<double>(d.x), DynamicBicycle::Input<double>(d.u));
      const double ay = f(DynamicBicycle::kVy) + d.x(DynamicBicycle::kR) * d.x(DynamicBicycle::kVx);
      max_lat_acc = std::max(max_lat_acc, std::abs(ay));
      // Compared until braking starts: the kinematic model has no standstill hold and would reverse.
      if (d.t_s <= o.brake_start_s) max_dev = std::max(max_dev, std::hypot(d.x(0) - k.x(0), d.x(1) - k.x(1)));
      if (stop_time < 0 && d.t_s > o.brake_start_s && d.x(DynamicBicycle::kVx) <= 1e-3) {
        stop_time = d.t_s;
        stop_x = d.x(0);
      }
      os << d.t_s << ',' << d.u(0) << ',' << d.u(1);
      for (int j = 0; j < 6; ++j) os << ',' << d.x(j);
      for (int j = 0; j < 4; ++j) os << ',' << k.x(j);
      os << ',' << ay << '\n';
    }
  });
  const auto& last = rd.samples.back();
  nlohmann::json summary = {
      {"command", "plant"},
      {"vehicle", params.name},
      {"tyre_model", o.tyre},
      {"settings", {{"speed_mps", o.speed_mps}, {"steer_amplitude_rad", o.steer_amplitude_rad},
                    {"steer_period_s", o.steer_period_s}, {"brake_start_s", o.brake_start_s},
                    {"brake_decel_mps2", o.brake_decel_mps2}, {"duration_s", o.duration_s}, {"dt_s", o.dt_s}}},
      {"results", {{"lateral_offset_m", last.x(1)}, {"max_lateral_acc_mps2", max_lat_acc},
                   {"max_dynamic_vs_kinematic_deviation_before_braking_m", max_dev}, {"stop_time_s", stop_time},
                   {"stop_position_m", stop_x}, {"cvode_steps", rd.last.steps},
                   {"cvode_rhs_evaluations", rd.last.rhs_evaluations}}},
      {"config", {{"vehicle", ConfigToJson(params)}}},
      {"provenance", ProvenanceJson()}};
  WriteFileAtomically(o.out_dir + "/summary.json", [&](std::ostream& os) { os << summary.dump(2) << '\n'; });
  if (!o.quiet) {
    std::cout << std::fixed << std::setprecision(3) << "plant: " << params.name << ", " << o.tyre << " tyres, " << o.speed_mps
              << " m/s, steering pulse then " << o.brake_decel_mps2 << " m/s^2 braking\n"
              << "  lateral offset after the pulse   " << last.x(1) << " m\n"
              << "  peak lateral acceleration        " << max_lat_acc << " m/s^2\n"
              << "  dynamic vs kinematic deviation   " << max_dev << " m (max, before braking)\n"
              << "  standstill at                    " << stop_time << " s, x = " << stop_x << " m\n"
              << "  wrote " << csv << " and " << o.out_dir << "/summary.json\n";
  }
  return kExitOk;
}

}  // namespace

static const SubcommandRegistrar kPlant("plant", [](CLI::App& app, Runner& run) {
  auto opts = std::make_shared<PlantOptions>();
  CLI::App* sub = app.add_subcommand("plant", "Open-loop vehicle-model simulation (CVODE): steering pulse, then an emergency stop");
  opts->config = AddConfigOption(
      sub, [opts](const ConfigFile& f) { LoadConfigSection(f, "vehicle", opts->vehicle); }, "vehicle");
  sub->add_option("--out", opts->out_dir, "Output folder (plant.csv, summary.json)")->check(kWritableDir)->capture_default_str();
  sub->add_option("--speed", opts->speed_mps, "Initial speed [m/s]")->capture_default_str();
  sub->add_option("--brake", opts->brake_decel_mps2, "Braking deceleration [m/s^2]")->capture_default_str();
  sub->add_option("--duration", opts->duration_s, "Simulated time [s]")->capture_default_str();
  sub->add_option("--dt", opts->dt_s, "Output and input-hold interval [s]")->capture_default_str();
  sub->add_option("--tyre", opts->tyre, "Tyre model")->check(CLI::IsMember({"linear", "fiala", "pacejka"}))->capture_default_str();
  AddVerbosityFlags(sub, opts->quiet);
  sub->footer(HelpFooter("  safelane plant --tyre fiala --speed 20 --out results/plant\n"
                         "  safelane config --defaults vehicle > car.json   # edit, then:\n"
                         "  safelane plant --config car.json --out results/plant-car"));
  sub->callback([opts, &run] { run = [opts] { return RunPlant(*opts); }; });
});

}  // namespace safelane::cli
