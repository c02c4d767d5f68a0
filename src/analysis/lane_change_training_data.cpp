#include "safelane/analysis/lane_change_training_data.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "safelane/core/error.hpp"

namespace safelane {

void LaneChangeTrainingDataOptions::Validate(const std::string& prefix) const {
  detector.Validate(prefix + ".detector");
  if (window_steps < 1 || window_steps > 1000) throw InvalidParameter(prefix + ".window_steps", "must be in [1, 1000]");
  detail::RequirePositive(window_period_s, prefix + ".window_period_s");
  if (profile_points < 2 || profile_points > 1000) throw InvalidParameter(prefix + ".profile_points", "must be in [2, 1000]");
  detail::RequirePositive(leader_rate_window_s, prefix + ".leader_rate_window_s");
  detail::RequirePositive(max_gap_rate_mps, prefix + ".max_gap_rate_mps");
  detail::RequirePositive(leader_length_m, prefix + ".leader_length_m");
  protocol.Validate(prefix + ".protocol");
}

std::vector<int> LaneChangeTrainingData::Select(int split) const {
  std::vector<int> out;
  for (std::size_t i = 0; i < examples.size(); ++i)
    if (split < 0 || examples[i].split == split) out.push_back(static_cast<int>(i));
  return out;
}

namespace {

// v at fractional sample index s (linear interpolation, clamped to the series).
double At(const std::vector<double>& v, double s) {
  const double c = std::clamp(s, 0.0, static_cast<double>(v.size() - 1));
  const std::size_t i = std::min(static_cast<std::size_t>(c), v.size() - 2);
  const double f = c - static_cast<double>(i);
  return v[i] + f * (v[i + 1] - v[i]);
}

// The nearest vehicles of lane `lane` (the data's numbering) ahead of (dx > 0) and behind
// (dx <= 0) the front of record i, dx between front centres as the data's positions are.
struct TargetLaneVehicles {
  const NgsimRecord* leader = nullptr;
  const NgsimRecord* follower = nullptr;
};
TargetLaneVehicles TargetLaneAt(const LateralTrack& track, std::size_t i, int lane, const SimultaneousRecords& others) {
  TargetLaneVehicles out;
  if (!others || lane == 0) return out;
  double ahead = std::numeric_limits<double>::infinity(), behind = ahead;
  for (const NgsimRecord* r : others(i)) {
    if (r->lane != lane) continue;
    const double dx = r->x_m - track.x_m[i];
    if (dx > 0.0 && dx < ahead) {
      ahead = dx;
      out.leader = r;
    } else if (dx <= 0.0 && -dx < behind) {
      behind = -dx;
      out.follower = r;
    }
  }
  return out;
}

}  // namespace

LaneChangeTrainingData LaneChangeExamplesOfTrack(const LateralTrack& track, int split,
                                                 const LaneChangeTrainingDataOptions& options,
                                                 const SimultaneousRecords& others) {
  options.Validate();
  track.Validate();
  LaneChangeTrainingData out;
  const DetectionResult d = DetectLaneChanges(track, options.detector);
  out.changes = static_cast<int>(d.changes.size());
  if (d.changes.empty()) return out;
  const double dt = track.dt_s;
  const long stride = std::lround(options.window_period_s / dt);
  if (stride < 1 || std::abs(static_cast<double>(stride) * dt - options.window_period_s) > 1e-6 * options.window_period_s)
    throw InvalidParameter("lane_change_data.window_period_s", "must be a whole number of the track's sample periods");
  const std::vector<double> x = SavitzkyGolay(track.x_m, dt, 0, options.detector.smoothing);
  const std::vector<double> vx = SavitzkyGolay(track.x_m, dt, 1, options.detector.smoothing);
  const std::vector<double> accel = SavitzkyGolay(track.speed_mps, dt, 1, options.detector.smoothing);
  const long rate_half = std::max(1L, std::lround(options.leader_rate_window_s / dt));
  const long n = static_cast<long>(track.size());
  for (const HumanLaneChange& h : d.changes) {
    const long i0 = static_cast<long>(h.start_index), i1 = static_cast<long>(h.end_index);
    const long first = i0 - (options.window_steps - 1) * stride;
    if (first < 0) {
      ++out.dropped_short_history;
      continue;
    }
    LaneChangeExample e;
    e.vehicle_id = track.vehicle_id;
    e.split = split;
    e.direction = h.direction;
    e.start_time_s = h.start_time_s;
    const double y0 = d.y_smooth_m[static_cast<std::size_t>(i0)], y1 = d.y_smooth_m[static_cast<std::size_t>(i1)];
    const double dir = h.direction > 0 ? 1.0 : -1.0;
    e.lane_width_m = std::abs(y1 - y0);
    e.start_speed_mps = vx[static_cast<std::size_t>(i0)];  // longitudinal: the residual's reference
    e.ego_length_m = track.geometry.length_m;
    e.ego_width_m = track.geometry.width_m;
    e.window_period_s = options.window_period_s;
    e.window.assign(static_cast<std::size_t>(options.window_steps * kLaneChangeFeatureCount), 0.0);
    for (int s = 0; s < options.window_steps; ++s) {
      const std::size_t i = static_cast<std::size_t>(first + s * stride);
      double* f = &e.window[static_cast<std::size_t>(s * kLaneChangeFeatureCount)];
      f[kLcSpeed] = track.speed_mps[i];
      f[kLcAccel] = accel[i];
      f[kLcTargetOffset] = dir * (d.y_smooth_m[i] - y1);
      f[kLcLateralSpeed] = dir * d.vy_mps[i];
      f[kLcLaneWidth] = e.lane_width_m;
      const double g = track.gap_m[i];
      double rate = 0.0;
      if (std::isfinite(g)) {
        const long a = std::max(0L, static_cast<long>(i) - rate_half), b = std::min(n - 1, static_cast<long>(i) + rate_half);
        const double ga = track.gap_m[static_cast<std::size_t>(a)], gb = track.gap_m[static_cast<std::size_t>(b)];
        rate = b > a ? (gb - ga) / (static_cast<double>(b - a) * dt) : 0.0;
        if (!std::isfinite(rate) || std::abs(rate) > options.max_gap_rate_mps) rate = 0.0;
      }
      SetLaneChangeNeighbourFeatures(f, kLcLeaderPresent, std::isfinite(g), g, rate);
      const TargetLaneVehicles tl = TargetLaneAt(track, i, h.to_lane, others);
      SetLaneChangeNeighbourFeatures(f, kLcTargetLeaderPresent, tl.leader != nullptr,
                                     tl.leader ? tl.leader->x_m - track.x_m[i] : 0.0,
                                     tl.leader ? tl.leader->speed_mps - track.speed_mps[i] : 0.0);
      SetLaneChangeNeighbourFeatures(f, kLcTargetFollowerPresent, tl.follower != nullptr,
                                     tl.follower ? track.x_m[i] - tl.follower->x_m : 0.0,
                                     tl.follower ? tl.follower->speed_mps - track.speed_mps[i] : 0.0);
    }
    if (std::isfinite(h.leader_gap_m) && std::isfinite(h.leader_speed_mps)) {
      LaneChangeNeighbour leader;
      leader.lane = LaneChangeNeighbour::Lane::kSource;
      leader.ahead = true;
      leader.gap_m = h.leader_gap_m;
      leader.speed_mps = std::max(0.0, h.leader_speed_mps);
      leader.length_m = options.leader_length_m;
      e.neighbours.push_back(leader);
    }
    const TargetLaneVehicles start = TargetLaneAt(track, static_cast<std::size_t>(i0), h.to_lane, others);
    for (const NgsimRecord* r : {start.leader, start.follower}) {
      if (!r || std::abs(r->x_m - track.x_m[static_cast<std::size_t>(i0)]) > kLcMaxGap_m) continue;
      LaneChangeNeighbour v;
      v.lane = LaneChangeNeighbour::Lane::kTarget;
      v.ahead = r == start.leader;
      v.gap_m = r->x_m - track.x_m[static_cast<std::size_t>(i0)];
      v.speed_mps = std::max(0.0, r->speed_mps);
      v.length_m = std::isfinite(r->length_m) && r->length_m > 0.0 ? r->length_m : options.leader_length_m;
      e.neighbours.push_back(v);
    }
    e.duration_s = static_cast<double>(i1 - i0) * dt;
    const double x0 = x[static_cast<std::size_t>(i0)];
    for (int k = 1; k <= options.profile_points; ++k) {
      const double t = e.duration_s * k / options.profile_points;
      const double s = static_cast<double>(i0) + t / dt;
      e.lateral_fraction.push_back((At(d.y_smooth_m, s) - y0) / (y1 - y0));
      e.longitudinal_residual_m.push_back(At(x, s) - x0 - e.start_speed_mps * t);
    }
    out.examples.push_back(std::move(e));
  }
  return out;
}

SimultaneousTracks::SimultaneousTracks(const std::vector<NgsimTrack>& tracks, double frame_period_s)
    : tracks_(tracks), frame_period_s_(frame_period_s), index_(tracks, frame_period_s) {}

SimultaneousRecords SimultaneousTracks::Of(std::size_t track) const {
  const long long scene = RecordingScene(tracks_[track], frame_period_s_);
  return [this, track, scene](std::size_t k) {
    std::vector<const NgsimRecord*> out;
    const auto range = index_.AtFrame(scene, tracks_[track].records[k].frame);
    for (const FrameIndex::Entry* e = range.first; e != range.second; ++e) {
      const NgsimTrack& other = tracks_[static_cast<std::size_t>(e->track)];
      if (other.vehicle_id != tracks_[track].vehicle_id) out.push_back(&other.records[static_cast<std::size_t>(e->sample)]);
    }
    return out;
  };
}

LaneChangeTrainingData BuildLaneChangeTrainingData(const std::vector<NgsimTrack>& tracks,
                                                   const LaneChangeTrainingDataOptions& options) {
  options.Validate();
  std::vector<int> ids;
  ids.reserve(tracks.size());
  for (const NgsimTrack& t : tracks) ids.push_back(t.vehicle_id);
  const std::vector<Split> splits = SplitByVehicleId(ids, options.protocol);
  const SimultaneousTracks simultaneous(tracks, options.protocol.frame_period_s);
  LaneChangeTrainingData all;
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    if (tracks[i].records.size() < 2) continue;
    const SimultaneousRecords others = simultaneous.Of(i);
    LaneChangeTrainingData one = LaneChangeExamplesOfTrack(ToLateralTrack(tracks[i]), static_cast<int>(splits[i]), options, others);
    all.changes += one.changes;
    all.dropped_short_history += one.dropped_short_history;
    for (LaneChangeExample& e : one.examples) all.examples.push_back(std::move(e));
  }
  return all;
}

}  // namespace safelane
