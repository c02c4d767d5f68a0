#include "safelane/traffic/driver.hpp"

#include "safelane/core/error.hpp"

namespace safelane {

const char* ToString(AgentType type) { return type == AgentType::kTruck ? "truck" : "car"; }

AgentType AgentTypeFromString(const std::string& name) {
  if (name == "car") return AgentType::kCar;
  if (name == "truck") return AgentType::kTruck;
  throw InvalidParameter("type", "must be \"car\" or \"truck\", got \"" + name + "\"");
}

AgentVehicle AgentVehicle::FromParameters(const VehicleParameters& p) {
  AgentVehicle v;
  v.name = p.name;
  v.geometry = p.geometry;
  v.max_accel_mps2 = p.max_accel_mps2;
  v.max_decel_mps2 = p.max_decel_mps2;
  return v;
}

AgentVehicle AgentVehicle::For(AgentType type) {
  return FromParameters(type == AgentType::kTruck ? VehicleParameters::RigidTruck() : VehicleParameters::Bmw320i());
}

void AgentVehicle::Validate(const std::string& prefix) const {
  geometry.Validate(prefix + ".geometry");
  detail::RequirePositive(max_accel_mps2, prefix + ".max_accel_mps2");
  detail::RequirePositive(max_decel_mps2, prefix + ".max_decel_mps2");
}

void DriverParameters::Validate(const std::string& prefix) const {
  idm.Validate(prefix);
  mobil.Validate(prefix);
  detail::RequireInRange(lane_change_duration_s, 1.0, 15.0, prefix + ".lane_change_duration_s");
  detail::RequireInRange(min_time_between_changes_s, 0.0, 600.0, prefix + ".min_time_between_changes_s");
}

DriverDistribution DriverDistribution::For(AgentType type) {
  DriverDistribution d;
  if (type == AgentType::kTruck) {
    d.desired_speed_mps = {22.0, 25.0};       // 80-90 km/h: EU truck speed limiter (Directive 92/6/EEC, 90 km/h)
    d.time_headway_s = {1.5, 2.5};
    d.min_gap_m = {2.0, 4.0};
    d.max_accel_mps2 = {0.3, 0.8};            // below RigidTruck's 1.5 m/s^2 traction limit
    d.comfortable_decel_mps2 = {1.5, 2.5};
    d.politeness = {0.0, 0.5};
    d.lane_change_duration_s = {4.0, 6.0};
  } else {
    d.desired_speed_mps = {27.0, 36.0};       // 97-130 km/h around IDM's 120 km/h
    d.time_headway_s = {1.0, 2.0};
    d.min_gap_m = {1.5, 3.0};
    d.max_accel_mps2 = {0.8, 2.0};
    d.comfortable_decel_mps2 = {1.5, 3.0};
    d.politeness = {0.0, 0.5};                // Treiber's MOBIL page: "realistic" 0 ... 0.5
    d.lane_change_duration_s = {3.0, 5.0};
  }
  return d;
}

DriverParameters DriverDistribution::Nominal() const {
  DriverParameters p;
  p.idm.desired_speed_mps = desired_speed_mps.Mid();
  p.idm.time_headway_s = time_headway_s.Mid();
  p.idm.min_gap_m = min_gap_m.Mid();
  p.idm.max_accel_mps2 = max_accel_mps2.Mid();
  p.idm.comfortable_decel_mps2 = comfortable_decel_mps2.Mid();
  p.mobil.politeness = politeness.Mid();
  p.lane_change_duration_s = lane_change_duration_s.Mid();
  return p;
}

DriverParameters DriverDistribution::Sample(SimRandom& rng) const {
  DriverParameters p;  // fixed order of draws: part of the reproducibility contract
  p.idm.desired_speed_mps = desired_speed_mps.Sample(rng);
  p.idm.time_headway_s = time_headway_s.Sample(rng);
  p.idm.min_gap_m = min_gap_m.Sample(rng);
  p.idm.max_accel_mps2 = max_accel_mps2.Sample(rng);
  p.idm.comfortable_decel_mps2 = comfortable_decel_mps2.Sample(rng);
  p.mobil.politeness = politeness.Sample(rng);
  p.lane_change_duration_s = lane_change_duration_s.Sample(rng);
  return p;
}

void DriverDistribution::Validate(const std::string& prefix) const {
  desired_speed_mps.Validate(prefix + ".desired_speed_mps", 0.5, 70.0);
  time_headway_s.Validate(prefix + ".time_headway_s", 0.1, 5.0);
  min_gap_m.Validate(prefix + ".min_gap_m", 0.0, 20.0);
  max_accel_mps2.Validate(prefix + ".max_accel_mps2", 0.05, 10.0);
  comfortable_decel_mps2.Validate(prefix + ".comfortable_decel_mps2", 0.05, 10.0);
  politeness.Validate(prefix + ".politeness", -1.0, 2.0);
  lane_change_duration_s.Validate(prefix + ".lane_change_duration_s", 1.0, 15.0);
}

}  // namespace safelane
