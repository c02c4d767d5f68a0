#pragma once
// Vehicle footprint: a rectangle centred on the vehicle's reference point.
#include <string>
#include "safelane/core/fields.hpp"

namespace safelane {

struct VehicleGeometry {
  double length_m = 4.508;  ///< bumper to bumper; default: CommonRoad vehicle 2 (BMW 320i)
  double width_m = 1.610;   ///< default: CommonRoad vehicle 2 (BMW 320i)

  /// Throws InvalidParameter naming `prefix + ".length_m"` etc. when not positive and finite.
  void Validate(const std::string& prefix = "geometry") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("length_m", s.length_m);
    v("width_m", s.width_m);
  }
};

}  // namespace safelane
