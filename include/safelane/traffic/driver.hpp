#pragma once
// Traffic agents' vehicles and drivers: cars and trucks with their footprint and acceleration
// limits taken from the cited parameter sets of safelane/dynamics (VehicleParameters::Bmw320i,
// VehicleParameters::RigidTruck), and per-driver IDM/MOBIL parameters drawn from documented
// uniform distributions (docs/simulation.md, "Driver population").
#include <string>

#include "safelane/core/geometry.hpp"
#include "safelane/dynamics/vehicle_parameters.hpp"
#include "safelane/traffic/idm.hpp"
#include "safelane/traffic/mobil.hpp"
#include "safelane/traffic/random.hpp"

namespace safelane {

enum class AgentType { kCar, kTruck };
const char* ToString(AgentType type);
AgentType AgentTypeFromString(const std::string& name);  ///< "car" | "truck"; throws InvalidParameter

/// What the traffic model needs of a vehicle: footprint and longitudinal limits.
struct AgentVehicle {
  std::string name;
  VehicleGeometry geometry;
  double max_accel_mps2 = 0.0;  ///< applied acceleration never exceeds this
  double max_decel_mps2 = 0.0;  ///< nor this braking magnitude
  static AgentVehicle FromParameters(const VehicleParameters& p);
  static AgentVehicle For(AgentType type);  ///< Bmw320i() for cars, RigidTruck() for trucks
  void Validate(const std::string& prefix = "vehicle") const;
};

struct DriverParameters {
  IdmParameters idm;
  MobilParameters mobil;
  bool mobil_enabled = true;                 ///< false: the driver changes lanes only when scripted
  double lane_change_duration_s = 4.0;       ///< T of the quintic lateral profile (project choice, 3-5 s)
  double min_time_between_changes_s = 4.0;   ///< no new MOBIL change earlier than this after one ends (project choice)
  void Validate(const std::string& prefix = "driver") const;
};

/// Uniform ranges of every driver parameter, for one vehicle type.
struct DriverDistribution {
  UniformRange desired_speed_mps;
  UniformRange time_headway_s;
  UniformRange min_gap_m;
  UniformRange max_accel_mps2;
  UniformRange comfortable_decel_mps2;
  UniformRange politeness;
  UniformRange lane_change_duration_s;
  /// Project choices around the IDM/MOBIL literature values (docs/simulation.md).
  static DriverDistribution For(AgentType type);
  /// The driver with every parameter at the middle of its range.
  DriverParameters Nominal() const;
  DriverParameters Sample(SimRandom& rng) const;
  void Validate(const std::string& prefix = "drivers") const;
};

}  // namespace safelane
