#pragma once
// The training data of the learned lane-change planner (docs/lane-change-planner.md): every
// lane change DetectLaneChanges (analysis/lane_change_detection.hpp) finds in a set of tracks,
// as a LaneChangeExample (planning/lane_change_example.hpp): the situation in the window
// before the detected start and the smoothed lateral and longitudinal profile of the change
// that follows, resampled on a fixed number of instants of its duration, with the duration.
//
// The ego's positions, lateral speed and acceleration are the detector's Savitzky-Golay smoothed
// series (the same smoothing as the detected starts, ends and comfort figures); its speed and
// the neighbours' gaps and speeds are the data's as recorded, and the leader's relative speed
// the central difference of the recorded gap over +- leader_rate_window_s.
//
// The target lane's leader and follower (the nearest vehicles of the target lane, by the data's
// lane numbers, ahead of and behind the ego's front) come from the other tracks of the same
// recording at the same frame (FrameIndex of prediction/neighbour_grid.hpp). In the simulation's
// data set every vehicle is a track. The metric NGSIM subset holds only sampled vehicles and
// drops the Preceding/Following ids, lengths and widths (its README): a target-lane vehicle is
// seen only where it is itself a sampled vehicle, a change of leader shows only as a jump of the
// gap, and the ego has the subset's default size (ToLateralTrack). A vehicle without a length in
// the data has `leader_length_m`. The safety penalty's neighbours are the source lane's leader
// (from the gap column) and the target lane's leader and follower within kLcMaxGap_m, at the
// start.
//
// Split: the prediction protocol's split by vehicle id (SplitByVehicleId of
// prediction/dataset.hpp over all tracks' ids), so a vehicle is in the same split for the
// predictors and for the planner, and the splits share no vehicle.
#include <functional>
#include <string>
#include <vector>

#include "safelane/analysis/lane_change_detection.hpp"
#include "safelane/planning/lane_change_example.hpp"
#include "safelane/prediction/dataset.hpp"
#include "safelane/prediction/neighbour_grid.hpp"

namespace safelane {

struct LaneChangeTrainingDataOptions {
  LaneChangeDetectorOptions detector;  ///< the analysis's detector, unchanged
  int window_steps = 10;               ///< situation window: 10 samples ...
  double window_period_s = 0.2;        ///< ... 0.2 s apart: the last 1.8 s before the start (project choice)
  int profile_points = 20;             ///< instants u_k = k / 20 of the change's duration (project choice)
  double leader_rate_window_s = 0.5;   ///< relative speed from d(gap)/dt over +- this
  double max_gap_rate_mps = 10.0;      ///< a faster gap change is a change of leader: relative speed unknown (0), as the protocol's
  double leader_length_m = 4.508;      ///< the leader's length when the data has none (BMW 320i, METHODS.md)
  ProtocolOptions protocol;            ///< its split fractions and seed
  void Validate(const std::string& prefix = "lane_change_data") const;
};

struct LaneChangeTrainingData {
  std::vector<LaneChangeExample> examples;
  int changes = 0;                 ///< detected lane changes
  int dropped_short_history = 0;   ///< detected, but the window would start before the track
  /// Examples of one split (0 train, 1 validation, 2 test; -1 = all), as indices.
  std::vector<int> Select(int split) const;
};

/// The other vehicles' records at the same instant as record i of a track (empty: none known).
using SimultaneousRecords = std::function<std::vector<const NgsimRecord*>(std::size_t i)>;

/// The other tracks' records at each record of tracks[i] (the same recording and frame; a
/// FrameIndex over all tracks, built once).
class SimultaneousTracks {
 public:
  SimultaneousTracks(const std::vector<NgsimTrack>& tracks, double frame_period_s);
  SimultaneousRecords Of(std::size_t track) const;

 private:
  const std::vector<NgsimTrack>& tracks_;
  double frame_period_s_;
  FrameIndex index_;
};

/// The examples of the changes DetectLaneChanges finds in `track`, all marked `split`; the
/// target lane's vehicles from `others` when given.
LaneChangeTrainingData LaneChangeExamplesOfTrack(const LateralTrack& track, int split,
                                                 const LaneChangeTrainingDataOptions& options = {},
                                                 const SimultaneousRecords& others = {});

/// The examples of every track, split by vehicle id. Throws InvalidParameter on invalid options.
LaneChangeTrainingData BuildLaneChangeTrainingData(const std::vector<NgsimTrack>& tracks,
                                                   const LaneChangeTrainingDataOptions& options = {});

}  // namespace safelane
