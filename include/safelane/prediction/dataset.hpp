#pragma once
// The standard NGSIM prediction protocol (Deo & Trivedi 2018, CS-LSTM code; docs/data.md):
// 10 Hz tracks downsampled to 5 Hz by frame number (frames with Frame_ID % 2 == 0), 3 s of
// history (16 samples including the present) and 5 s of future (25 samples), positions
// relative to the target's present position, split by vehicle id 70/10/20 (a seeded shuffle
// of the sorted ids: deterministic). Also: lane changes (keep / left / right) with the time
// the front centre crosses into the new lane, and the network input features, computed by
// the same function in training and in the predictors.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "safelane/core/highway.hpp"
#include "safelane/prediction/ngsim.hpp"
#include "safelane/prediction/predictor.hpp"
#include "safelane/core/fields.hpp"

namespace safelane {

/// NGSIM US-101 lanes 1-6 as a uniform safelane Highway (lanes counted from the right, y to
/// the left = -Local_X): the subset's boundaries 3.81 ... 17.83 m are fitted by a 3.505 m lane
/// width to within 0.16 m. Used only for the lane-offset input feature.
HighwayParameters NgsimUs101Highway();

enum class Manoeuvre : int { kKeep = 0, kLeft = 1, kRight = 2 };
std::string ToString(Manoeuvre m);

struct LaneChange {
  long frame = 0;       ///< first frame in the new lane
  double time_s = 0.0;  ///< frame * frame period
  int from_lane = 0, to_lane = 0;  ///< NGSIM numbering (1 = leftmost)
  Manoeuvre direction = Manoeuvre::kKeep;
};

enum class Split : int { kTrain = 0, kValidation = 1, kTest = 2 };
std::string ToString(Split s);

struct ProtocolOptions {
  double frame_period_s = 0.1;     ///< NGSIM: 10 Hz
  int frame_stride = 2;            ///< 10 Hz -> 5 Hz
  int history_steps = 16;          ///< 3 s at 5 Hz, including the present
  int future_steps = 25;           ///< 5 s at 5 Hz
  double min_lane_dwell_s = 1.0;   ///< a lane change counts only if the vehicle stays this long in each lane (subset README)
  double intention_horizon_s = 4.0;  ///< label left/right if the crossing is within this time ahead (CS-LSTM: +-4 s)
  double heading_window_s = 0.4;   ///< heading from the backward difference of positions over this window (causal)
  double max_gap_rate_mps = 10.0;  ///< leader speed from d(gap)/dt; a faster gap change is a change of leader (unknown)
  double train_fraction = 0.7, validation_fraction = 0.1;  ///< rest = test
  std::uint64_t split_seed = 0;    ///< seed of the id shuffle
  HighwayParameters highway = NgsimUs101Highway();
  void Validate(const std::string& prefix = "protocol") const;
  double sample_period_s() const { return frame_period_s * frame_stride; }

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("frame_period_s", s.frame_period_s);
    v("frame_stride", s.frame_stride);
    v("history_steps", s.history_steps);
    v("future_steps", s.future_steps);
    v("min_lane_dwell_s", s.min_lane_dwell_s);
    v("intention_horizon_s", s.intention_horizon_s);
    v("heading_window_s", s.heading_window_s);
    v("max_gap_rate_mps", s.max_gap_rate_mps);
    v("train_fraction", s.train_fraction);
    v("validation_fraction", s.validation_fraction);
    v("split_seed", s.split_seed);
    v("highway", s.highway);
  }
};

/// A track at the protocol's rate, ready for windows.
struct ProcessedTrack {
  int vehicle_id = 0;
  VehicleGeometry geometry;
  std::vector<HistorySample> samples;  ///< 5 Hz, oldest first; state.t_s = frame * frame period
  std::vector<long> frames;            ///< Frame_ID of each sample
  /// Which recording the frames count in: tracks with equal `scene` and equal Frame_IDs are
  /// simultaneous (the neighbours of neighbour_grid.hpp). Global_Time / frame period - Frame_ID
  /// of the first record (NGSIM US-101's three 15-min periods each number their frames from
  /// their own origin; the simulation's episodes have distinct Frame_IDs); 0 without Global_Time.
  long long scene = 0;
  std::vector<LaneChange> changes;     ///< in time order
  Split split = Split::kTrain;
};

/// One prediction instant: present = track.samples[present].
struct Window {
  int track = 0;
  int present = 0;
  bool has_future = false;     ///< the 25 future samples exist
  Manoeuvre label = Manoeuvre::kKeep;   ///< a crossing within (t, t + intention_horizon]
  bool label_known = false;    ///< a crossing in the horizon, or the track goes on for the whole horizon
  double time_to_change_s = -1;    ///< to the next crossing; < 0 = none in the track
  double time_since_change_s = -1; ///< since the last crossing; < 0 = none
};

/// Lane changes of a track from its per-frame lanes, counting a change only when the vehicle
/// stays at least min_lane_dwell_s in each lane (shorter stays are merged into the previous lane).
std::vector<LaneChange> DetectLaneChanges(const NgsimTrack& track, const ProtocolOptions& options);
/// The recording a reader's track counts its frames in (ProcessedTrack::scene): Global_Time /
/// frame period - Frame_ID of its first record; 0 without Global_Time.
long long RecordingScene(const NgsimTrack& track, double frame_period_s);
/// Downsampling, heading, leader speed and lane changes.
ProcessedTrack ProcessTrack(const NgsimTrack& track, const ProtocolOptions& options);
/// All windows of a processed track that have a full history.
void AppendWindows(const ProcessedTrack& track, int track_index, const ProtocolOptions& options, std::vector<Window>& out);
/// The protocol's split of a set of vehicle ids: each id -> Split.
std::vector<Split> SplitByVehicleId(const std::vector<int>& ids, const ProtocolOptions& options);

struct Dataset {
  ProtocolOptions options;
  std::vector<ProcessedTrack> tracks;
  std::vector<Window> windows;
  std::string source;  ///< what it was built from
  /// Windows of one split (or all) with the given requirements.
  std::vector<int> Select(int split /* -1 = all */, bool need_future, bool need_label) const;
};
Dataset BuildDataset(const std::vector<NgsimTrack>& tracks, const ProtocolOptions& options, const std::string& source);
/// Reads a directory of the metric subset, or an official export file, into a dataset.
Dataset LoadDataset(const std::string& path, const ProtocolOptions& options = {});

// --- network inputs and targets --------------------------------------------------------

/// Input features of one history step (kFeatureCount values), in this order:
/// dx, dy (relative to the present position), speed, acceleration, lateral offset from the
/// centre of the present lane, leader present (0/1), leader gap (clipped to 100 m; 100 if
/// none), time headway gap/speed (clipped to 10 s; 10 if none), leader speed - own speed (0 if none).
constexpr int kFeatureCount = 9;
inline const std::array<const char*, kFeatureCount>& FeatureNames() {
  static const std::array<const char*, kFeatureCount> names = {"dx_m", "dy_m", "speed_mps", "accel_mps2", "lane_offset_m",
                                                               "leader_present", "leader_gap_m", "time_headway_s",
                                                               "leader_rel_speed_mps"};
  return names;
}
constexpr double kFeatureMaxGap_m = 100.0;
constexpr double kFeatureMaxHeadway_s = 10.0;

/// Features of `steps` history samples (oldest first, last = present), written step-major
/// to out[steps * kFeatureCount].
void HistoryFeatures(const HistorySample* samples, int steps, const Highway& highway, float* out);

/// The constant-velocity reference of the networks: p0 + v0 t (cos psi0, sin psi0).
inline void ConstantVelocityOffset(const TrajectoryPoint& p0, double t_s, double& dx, double& dy) {
  dx = p0.speed_mps * std::cos(p0.heading_rad) * t_s;
  dy = p0.speed_mps * std::sin(p0.heading_rad) * t_s;
}

/// Resamples an agent's history (any rate) at present - k * period, k = steps-1 .. 0, by
/// linear interpolation in time; before the first sample it extrapolates backwards at the
/// first sample's velocity; leader values come from the nearest sample.
std::vector<HistorySample> ResampleHistory(const AgentHistory& agent, int steps, double period_s);

}  // namespace safelane
