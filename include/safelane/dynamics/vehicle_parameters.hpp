#pragma once
// Vehicle parameter sets for the single-track models, from cited sources (see docs/models.md).
#include <string>

#include "safelane/core/geometry.hpp"
#include "safelane/core/fields.hpp"

namespace safelane {

/// Lateral tyre characteristic per axle, in Pacejka Magic Formula form:
/// F_y = D F_z sin(C atan(B alpha - E (B alpha - atan(B alpha)))). The cornering stiffness of
/// the axle is B C D F_z; the linear and Fiala models use that stiffness and the friction D.
struct TyreParameters {
  double B = 15.47;      ///< stiffness factor [1/rad]; CommonRoad vehicle 2: |p_ky1| / (p_cy1 p_dy1)
  double C = 1.3507;     ///< shape factor; CommonRoad vehicle 2: p_cy1
  double D = 1.0489;     ///< peak friction coefficient; CommonRoad vehicle 2: p_dy1
  double E = -0.0074722; ///< curvature factor; CommonRoad vehicle 2: p_ey1
  double CorneringStiffnessPerLoad() const { return B * C * D; }  ///< [1/rad]
  void Validate(const std::string& prefix) const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("B", s.B);
    v("C", s.C);
    v("D", s.D);
    v("E", s.E);
  }
};

struct VehicleParameters {
  std::string name = "bmw-320i";
  VehicleGeometry geometry;              ///< footprint (length, width)
  double mass_kg = 1093.3;
  double yaw_inertia_kgm2 = 1791.6;      ///< I_z
  double cg_to_front_axle_m = 1.156;     ///< l_f
  double cg_to_rear_axle_m = 1.423;      ///< l_r
  double cg_height_m = 0.575;            ///< h_cg (kept for load transfer; the models here ignore it)
  double max_steering_rad = 1.066;       ///< |delta| limit
  double max_steering_rate_radps = 0.4;  ///< |delta'| limit
  double max_accel_mps2 = 11.5;          ///< CommonRoad's a_max (a friction-level bound, not engine power)
  double max_decel_mps2 = 11.5;          ///< hardest braking magnitude
  TyreParameters front_tyre;
  TyreParameters rear_tyre;

  double wheelbase_m() const { return cg_to_front_axle_m + cg_to_rear_axle_m; }
  double front_axle_load_N() const;  ///< static: m g l_r / L
  double rear_axle_load_N() const;   ///< static: m g l_f / L
  double front_cornering_stiffness_Nprad() const;
  double rear_cornering_stiffness_Nprad() const;

  /// Throws InvalidParameter naming the first bad field, prefixed by `prefix`.
  void Validate(const std::string& prefix = "vehicle") const;

  /// CommonRoad vehicle 2 (BMW 320i), `parameters_vehicle2`, converted to SI
  /// (Althoff, Koschi, Manzinger: "CommonRoad: Composable benchmarks for motion planning on
  /// roads", IEEE IV 2017; vehicle model documentation 2020a).
  static VehicleParameters Bmw320i();
  /// A two-axle 18 t rigid lorry at the EU limits of Directive 96/53/EC (12.0 m x 2.55 m,
  /// 18 t); braking 5.0 m/s^2, the UN ECE R13 minimum for category N3 (see docs/models.md).
  static VehicleParameters RigidTruck();

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("name", s.name);
    v("geometry", s.geometry);
    v("mass_kg", s.mass_kg);
    v("yaw_inertia_kgm2", s.yaw_inertia_kgm2);
    v("cg_to_front_axle_m", s.cg_to_front_axle_m);
    v("cg_to_rear_axle_m", s.cg_to_rear_axle_m);
    v("cg_height_m", s.cg_height_m);
    v("max_steering_rad", s.max_steering_rad);
    v("max_steering_rate_radps", s.max_steering_rate_radps);
    v("max_accel_mps2", s.max_accel_mps2);
    v("max_decel_mps2", s.max_decel_mps2);
    v("front_tyre", s.front_tyre);
    v("rear_tyre", s.rear_tyre);
  }
};

}  // namespace safelane
