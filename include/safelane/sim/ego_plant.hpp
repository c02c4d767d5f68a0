#pragma once
// The ego vehicle's plant: the dynamic single-track model (safelane/dynamics/dynamic_bicycle.hpp,
// with its tyre model) integrated by SUNDIALS CVODE over one control period under a held input.
// The command is limited as the MPC limits it: steering to +-max_steering_rad, steering change
// per period to max_steering_rate_radps * period (the input is a zero-order hold, so the rate
// limit bounds the step between consecutive holds), acceleration to [-max_decel, max_accel].
// CVODE trouble is a status (PlantStepResult), never an exception.
#include <string>

#include "safelane/core/state.hpp"
#include "safelane/dynamics/cvode_integrator.hpp"
#include "safelane/dynamics/dynamic_bicycle.hpp"
#include "safelane/core/fields.hpp"

namespace safelane {

struct EgoPlantOptions {
  double period_s = 0.1;               ///< control period: the MPC runs at 10 Hz
  DynamicBicycleOptions model;         ///< tyre model and low-speed blending
  CvodeOptions cvode;                  ///< BDF, rtol 1e-8, atol 1e-9 (dynamics defaults)
  void Validate(const std::string& prefix = "plant") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("period_s", s.period_s);
    v("model", s.model);
    v("cvode", s.cvode);
  }
};

struct PlantStepResult {
  bool ok = true;
  std::string message;        ///< CVODE's flag message when !ok
  ControlInput applied;       ///< the input after the limits
  bool limited = false;       ///< a limit changed the command
  long cvode_steps = 0;       ///< internal CVODE steps of this period
};

class EgoPlant {
 public:
  EgoPlant(const VehicleParameters& vehicle, const VehicleState& initial, const EgoPlantOptions& options = {},
           const ControlInput& initial_input = {});

  /// Applies `command` (limited) for one period. On a CVODE failure the state stays where the
  /// integrator stopped and the result says why; time() then is the time reached.
  PlantStepResult Step(const ControlInput& command);
  /// The command after the limits, given the previous applied input (no state change).
  ControlInput Limit(const ControlInput& command, bool* limited = nullptr) const;

  const VehicleState& state() const { return state_; }
  double time_s() const { return time_s_; }
  const ControlInput& last_input() const { return input_; }
  double accel_mps2() const { return input_.accel_mps2; }  ///< the held longitudinal command
  const VehicleParameters& vehicle() const { return model_.parameters(); }
  const EgoPlantOptions& options() const { return options_; }

 private:
  DynamicBicycle model_;
  EgoPlantOptions options_;
  CvodeIntegrator integrator_;
  DynamicBicycle::Input<double> u_;
  VehicleState state_;
  ControlInput input_;
  double time_s_ = 0.0;
};

}  // namespace safelane
