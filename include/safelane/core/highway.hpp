#pragma once
// A straight multi-lane highway. The x axis points along the road (Frenet s = x), the y axis
// to the left (Frenet d = y - reference). Lanes are numbered 1..lane_count from the right.
#include <string>
#include "safelane/core/fields.hpp"

namespace safelane {

struct FrenetPoint {
  double s_m = 0.0;  ///< arc length along the road reference line
  double d_m = 0.0;  ///< signed lateral offset, positive to the left
};

struct HighwayParameters {
  int lane_count = 3;                   ///< number of lanes
  double lane_width_m = 3.75;           ///< typical motorway lane width (EU/German RAA: 3.50-3.75 m)
  double first_lane_center_y_m = -3.75; ///< y of lane 1's centre: lane 2's centre is then y = 0
  double reference_y_m = 0.0;           ///< y of the Frenet reference line (d = y - reference_y_m)
  void Validate(const std::string& prefix = "highway") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("lane_count", s.lane_count);
    v("lane_width_m", s.lane_width_m);
    v("first_lane_center_y_m", s.first_lane_center_y_m);
    v("reference_y_m", s.reference_y_m);
  }
};

class Highway {
 public:
  explicit Highway(const HighwayParameters& params = {});

  const HighwayParameters& parameters() const noexcept { return params_; }
  int lane_count() const noexcept { return params_.lane_count; }
  double lane_width_m() const noexcept { return params_.lane_width_m; }

  /// Lateral position of the centre of lane `lane` (1-based); throws std::out_of_range.
  double LaneCenterY(int lane) const;
  /// The lane containing lateral position y, or 0 when y is off the road.
  int LaneAt(double y_m) const;
  /// The lane whose centre is nearest to y (clamped to the road).
  int NearestLane(double y_m) const;
  double RightEdgeY() const noexcept;
  double LeftEdgeY() const noexcept;
  bool OnRoad(double y_m) const noexcept { return y_m >= RightEdgeY() && y_m <= LeftEdgeY(); }

  FrenetPoint ToFrenet(double x_m, double y_m) const noexcept { return {x_m, y_m - params_.reference_y_m}; }
  void FromFrenet(const FrenetPoint& p, double& x_m, double& y_m) const noexcept {
    x_m = p.s_m;
    y_m = p.d_m + params_.reference_y_m;
  }

 private:
  HighwayParameters params_;
};

}  // namespace safelane
