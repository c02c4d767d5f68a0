#include "safelane/prediction/dataset.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "safelane/core/error.hpp"
#include "safelane/core/math.hpp"

namespace safelane {

HighwayParameters NgsimUs101Highway() {
  HighwayParameters p;
  p.lane_count = 6;
  p.lane_width_m = 3.505;  // (17.83 - 3.81) / 4: mean spacing of the subset's lane boundaries
  // Left edge fitted at Local_X = 3.81 - 3.505 = 0.305 m; lane 1 (safelane, rightmost) = NGSIM lane 6.
  p.first_lane_center_y_m = -(0.305 + 5.5 * 3.505);
  p.reference_y_m = 0.0;
  return p;
}

std::string ToString(Manoeuvre m) {
  switch (m) {
    case Manoeuvre::kKeep: return "keep";
    case Manoeuvre::kLeft: return "left";
    case Manoeuvre::kRight: return "right";
  }
  return "keep";
}

std::string ToString(Split s) {
  switch (s) {
    case Split::kTrain: return "train";
    case Split::kValidation: return "validation";
    case Split::kTest: return "test";
  }
  return "train";
}

void ProtocolOptions::Validate(const std::string& prefix) const {
  detail::RequirePositive(frame_period_s, prefix + ".frame_period_s");
  if (frame_stride < 1) throw InvalidParameter(prefix + ".frame_stride", "must be at least 1");
  if (history_steps < 2) throw InvalidParameter(prefix + ".history_steps", "must be at least 2");
  if (future_steps < 1) throw InvalidParameter(prefix + ".future_steps", "must be at least 1");
  detail::RequireNonNegative(min_lane_dwell_s, prefix + ".min_lane_dwell_s");
  detail::RequirePositive(intention_horizon_s, prefix + ".intention_horizon_s");
  detail::RequirePositive(heading_window_s, prefix + ".heading_window_s");
  detail::RequirePositive(max_gap_rate_mps, prefix + ".max_gap_rate_mps");
  detail::RequireInRange(train_fraction, 0.0, 1.0, prefix + ".train_fraction");
  detail::RequireInRange(validation_fraction, 0.0, 1.0 - train_fraction, prefix + ".validation_fraction");
  highway.Validate(prefix + ".highway");
}

std::vector<LaneChange> DetectLaneChanges(const NgsimTrack& track, const ProtocolOptions& options) {
  struct Segment {
    int lane;
    std::size_t begin, end;  // [begin, end) record indices
  };
  std::vector<Segment> seg;
  const auto& r = track.records;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const int lane = r[i].lane;
    if (lane <= 0) {  // unknown lane: continues the current segment
      if (!seg.empty()) seg.back().end = i + 1;
      continue;
    }
    if (!seg.empty() && seg.back().lane == lane) seg.back().end = i + 1;
    else seg.push_back({lane, i, i + 1});
  }
  const std::size_t dwell = static_cast<std::size_t>(std::lround(options.min_lane_dwell_s / options.frame_period_s));
  // Merge stays shorter than the dwell into the previous lane (the first into the next).
  std::vector<Segment> merged;
  for (std::size_t k = 0; k < seg.size(); ++k) {
    Segment s = seg[k];
    if (s.end - s.begin < dwell) {
      if (!merged.empty()) {
        merged.back().end = s.end;
        continue;
      }
      if (k + 1 < seg.size()) {
        seg[k + 1].begin = s.begin;
        continue;
      }
    }
    if (!merged.empty() && merged.back().lane == s.lane) merged.back().end = s.end;
    else merged.push_back(s);
  }
  std::vector<LaneChange> out;
  for (std::size_t k = 1; k < merged.size(); ++k) {
    // The crossing is the first record of the last stay in the new lane before the end of
    // the merged segment: skip flicker that was merged into the previous segment.
    std::size_t first = merged[k].begin;
    LaneChange c;
    c.frame = r[first].frame;
    c.time_s = static_cast<double>(c.frame) * options.frame_period_s;
    c.from_lane = merged[k - 1].lane;
    c.to_lane = merged[k].lane;
    c.direction = c.to_lane < c.from_lane ? Manoeuvre::kLeft : Manoeuvre::kRight;
    out.push_back(c);
  }
  return out;
}

long long RecordingScene(const NgsimTrack& track, double frame_period_s) {
  const auto& r = track.records;
  if (r.empty() || r.front().global_time_ms < 0) return 0;
  return std::llround(static_cast<double>(r.front().global_time_ms) / (1000.0 * frame_period_s)) - r.front().frame;
}

ProcessedTrack ProcessTrack(const NgsimTrack& track, const ProtocolOptions& options) {
  ProcessedTrack out;
  out.vehicle_id = track.vehicle_id;
  out.geometry = track.geometry;
  out.changes = DetectLaneChanges(track, options);
  const auto& r = track.records;
  out.scene = RecordingScene(track, options.frame_period_s);
  const long w = std::max<long>(1, std::lround(options.heading_window_s / options.frame_period_s));
  const double dt = static_cast<double>(w) * options.frame_period_s;
  out.samples.reserve(r.size() / options.frame_stride + 1);
  double heading = 0.0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (r[i].frame % options.frame_stride != 0) continue;
    HistorySample s;
    s.state.t_s = static_cast<double>(r[i].frame) * options.frame_period_s;
    s.state.x_m = r[i].x_m;
    s.state.y_m = r[i].y_m;
    s.state.speed_mps = r[i].speed_mps;
    s.state.accel_mps2 = r[i].accel_mps2;
    // Causal heading: backward difference (forward only at the start of a track).
    const std::size_t a = i >= static_cast<std::size_t>(w) ? i - w : 0;
    const std::size_t b = i >= static_cast<std::size_t>(w) ? i : std::min(r.size() - 1, static_cast<std::size_t>(w));
    const double ddx = r[b].x_m - r[a].x_m, ddy = r[b].y_m - r[a].y_m;
    if (std::hypot(ddx, ddy) > 0.05) heading = std::atan2(ddy, ddx);  // else keep the last (standstill)
    s.state.heading_rad = heading;
    s.leader_gap_m = r[i].gap_m;
    if (i >= static_cast<std::size_t>(w) && std::isfinite(r[i].gap_m) && std::isfinite(r[i - w].gap_m)) {
      const double rate = (r[i].gap_m - r[i - w].gap_m) / dt;
      if (std::abs(rate) <= options.max_gap_rate_mps) s.leader_speed_mps = std::max(0.0, r[i].speed_mps + rate);
    }
    out.samples.push_back(s);
    out.frames.push_back(r[i].frame);
  }
  return out;
}

void AppendWindows(const ProcessedTrack& t, int track_index, const ProtocolOptions& options, std::vector<Window>& out) {
  const int n = static_cast<int>(t.samples.size());
  if (n < options.history_steps) return;
  const double end_time = t.samples.back().state.t_s;
  std::size_t next = 0;  // first change after the present
  for (int k = options.history_steps - 1; k < n; ++k) {
    const double now = t.samples[k].state.t_s;
    while (next < t.changes.size() && t.changes[next].time_s <= now + 1e-9) ++next;
    Window w;
    w.track = track_index;
    w.present = k;
    w.has_future = k + options.future_steps < n;
    if (next < t.changes.size()) w.time_to_change_s = t.changes[next].time_s - now;
    if (next > 0) w.time_since_change_s = now - t.changes[next - 1].time_s;
    if (w.time_to_change_s > 0 && w.time_to_change_s <= options.intention_horizon_s + 1e-9) {
      w.label = t.changes[next].direction;
      w.label_known = true;
    } else {
      w.label = Manoeuvre::kKeep;
      w.label_known = end_time - now >= options.intention_horizon_s - 1e-9;
    }
    out.push_back(w);
  }
}

namespace {
std::uint64_t SplitMix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
}  // namespace

std::vector<Split> SplitByVehicleId(const std::vector<int>& ids, const ProtocolOptions& options) {
  std::vector<int> unique = ids;
  std::sort(unique.begin(), unique.end());
  unique.erase(std::unique(unique.begin(), unique.end()), unique.end());
  // Fisher-Yates with SplitMix64: the same on every platform (std::shuffle is not).
  std::uint64_t state = options.split_seed;
  for (std::size_t i = unique.size(); i > 1; --i) std::swap(unique[i - 1], unique[SplitMix64(state) % i]);
  const std::size_t n = unique.size();
  const std::size_t n_train = static_cast<std::size_t>(std::lround(options.train_fraction * n));
  const std::size_t n_val = static_cast<std::size_t>(std::lround(options.validation_fraction * n));
  std::map<int, Split> of;
  for (std::size_t i = 0; i < n; ++i) of[unique[i]] = i < n_train ? Split::kTrain : (i < n_train + n_val ? Split::kValidation : Split::kTest);
  std::vector<Split> out;
  out.reserve(ids.size());
  for (int id : ids) out.push_back(of[id]);
  return out;
}

std::vector<int> Dataset::Select(int split, bool need_future, bool need_label) const {
  std::vector<int> out;
  for (std::size_t i = 0; i < windows.size(); ++i) {
    const Window& w = windows[i];
    if (split >= 0 && static_cast<int>(tracks[w.track].split) != split) continue;
    if (need_future && !w.has_future) continue;
    if (need_label && !w.label_known) continue;
    out.push_back(static_cast<int>(i));
  }
  return out;
}

Dataset BuildDataset(const std::vector<NgsimTrack>& tracks, const ProtocolOptions& options, const std::string& source) {
  options.Validate();
  Dataset d;
  d.options = options;
  d.source = source;
  std::vector<int> ids;
  for (const auto& t : tracks) ids.push_back(t.vehicle_id);
  const std::vector<Split> splits = SplitByVehicleId(ids, options);
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    ProcessedTrack p = ProcessTrack(tracks[i], options);
    p.split = splits[i];
    d.tracks.push_back(std::move(p));
    AppendWindows(d.tracks.back(), static_cast<int>(d.tracks.size() - 1), options, d.windows);
  }
  return d;
}

Dataset LoadDataset(const std::string& path, const ProtocolOptions& options) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return BuildDataset(ReadSubsetDirectory(path), options, path);
  if (!std::filesystem::exists(path, ec)) throw InputError(path, 0, "no such file or directory");
  return BuildDataset(ReadOfficialTracks(path), options, path);
}

void HistoryFeatures(const HistorySample* s, int steps, const Highway& highway, float* out) {
  const TrajectoryPoint& p0 = s[steps - 1].state;
  const double centre = highway.LaneCenterY(highway.NearestLane(p0.y_m));
  for (int k = 0; k < steps; ++k) {
    const HistorySample& h = s[k];
    float* f = out + k * kFeatureCount;
    f[0] = static_cast<float>(h.state.x_m - p0.x_m);
    f[1] = static_cast<float>(h.state.y_m - p0.y_m);
    f[2] = static_cast<float>(h.state.speed_mps);
    f[3] = static_cast<float>(h.state.accel_mps2);
    f[4] = static_cast<float>(h.state.y_m - centre);
    const bool leader = std::isfinite(h.leader_gap_m);
    const double gap = leader ? std::clamp(h.leader_gap_m, 0.0, kFeatureMaxGap_m) : kFeatureMaxGap_m;
    f[5] = leader ? 1.0f : 0.0f;
    f[6] = static_cast<float>(gap);
    f[7] = static_cast<float>(leader ? std::min(gap / std::max(h.state.speed_mps, 0.1), kFeatureMaxHeadway_s) : kFeatureMaxHeadway_s);
    f[8] = static_cast<float>(leader && std::isfinite(h.leader_speed_mps) ? std::clamp(h.leader_speed_mps - h.state.speed_mps, -20.0, 20.0) : 0.0);
  }
}

std::vector<HistorySample> ResampleHistory(const AgentHistory& agent, int steps, double period_s) {
  const auto& h = agent.samples;
  if (h.empty()) throw std::invalid_argument("agent " + std::to_string(agent.id) + " has an empty history");
  constexpr double kSameTime_s = 1e-6;  // sample times closer than this are the same instant
  const double t0 = h.back().state.t_s;
  std::vector<HistorySample> out(steps);
  std::size_t hi = h.size() - 1;
  for (int j = steps - 1; j >= 0; --j) {
    const double t = t0 - (steps - 1 - j) * period_s;
    while (hi > 0 && h[hi - 1].state.t_s >= t - kSameTime_s) --hi;  // h[hi] = first sample at or after t
    HistorySample s;
    if (std::abs(h[hi].state.t_s - t) <= kSameTime_s) {
      s = h[hi];
    } else if (hi == 0) {  // before the first sample: constant velocity backwards
      s = h[0];
      const double dt = t - h[0].state.t_s;
      s.state.x_m += h[0].state.speed_mps * std::cos(h[0].state.heading_rad) * dt;
      s.state.y_m += h[0].state.speed_mps * std::sin(h[0].state.heading_rad) * dt;
      s.state.accel_mps2 = 0.0;
    } else {
      const HistorySample& a = h[hi - 1];
      const HistorySample& b = h[hi];
      const double w = (t - a.state.t_s) / (b.state.t_s - a.state.t_s);
      s.state.x_m = a.state.x_m + w * (b.state.x_m - a.state.x_m);
      s.state.y_m = a.state.y_m + w * (b.state.y_m - a.state.y_m);
      s.state.speed_mps = a.state.speed_mps + w * (b.state.speed_mps - a.state.speed_mps);
      s.state.accel_mps2 = a.state.accel_mps2 + w * (b.state.accel_mps2 - a.state.accel_mps2);
      s.state.heading_rad = WrapAngle(a.state.heading_rad + w * WrapAngle(b.state.heading_rad - a.state.heading_rad));
      const HistorySample& near = w < 0.5 ? a : b;
      s.leader_gap_m = near.leader_gap_m;
      s.leader_speed_mps = near.leader_speed_mps;
    }
    s.state.t_s = t;
    out[j] = s;
  }
  return out;
}

}  // namespace safelane
