#pragma once
// The neighbour context of a predicted vehicle (the social model's input, networks.hpp):
// eight slots, the leader and the follower in its own lane and in each adjacent lane and the
// second leader in each adjacent lane, each a short history of where that vehicle was relative
// to the target.
//
// Slots. At the present, a vehicle is in the target's own lane, the lane to its left (+y) or to
// its right (-y) by Highway::LaneAt of its lateral position (off the road: in no slot; the
// target's own lane is NearestLane when it is itself off the road). In each of these lanes the
// leader is the nearest vehicle with 0 < dx <= ahead_m and the follower the nearest with
// -behind_m <= dx <= 0, dx = x_other - x_target of the reference points (state.x_m: the centre
// in the simulation's closed loop; the front centre in NGSIM-format data, which both the NGSIM
// subset and the simulated data set are); in an adjacent lane the second leader is the next
// vehicle ahead of its leader within the same range. A lane beyond the road edge has no
// vehicles: its slots stay empty. Defaults: 100 m ahead (a gap of 100 m closes within the 5 s
// horizon only at 20 m/s of closing speed, beyond what highway traffic shows) and 50 m behind
// (a follower matters by closing up or being cut in front of, over a shorter range: project
// choice).
//
// Why eight slots and not CS-LSTM's 13 x 3 grid (Deo & Trivedi 2018: 39 cells of 15 ft over
// +-90 ft in three lanes, a convolutional pooling over the cells): the grid's cells are mostly
// empty and its convolution needs much data to learn that; on the NGSIM subset (only sampled
// vehicles: typically no neighbour at all, see docs/prediction.md) and a few hundred thousand
// simulated windows, named slots with their distance as a feature carry the nearest neighbours
// in a few numbers per step, and the slots a lane-change decision looks at (MOBIL: the leaders
// and followers of the own and the target lane) are among them. The second leaders are there
// because a car that cuts in ahead of the target is often not the nearest one ahead in its lane
// but the next one (docs/prediction.md, "Why the neighbours helped so little", has the counts).
//
// Features of a slot at each history step k (the slot's vehicle is chosen at the present and
// followed back through its own history): presence (1/0), relative x, relative y and relative
// speed (speed_other - speed_target) [m, m, m/s], the neighbour's own lateral speed
// (speed sin heading, +y = left) [m/s], its lateral offset from the centre of the target's
// lane (its present lane, the one the slots are chosen by) [m] and its own longitudinal
// acceleration [m/s^2]. The lateral speed and offset make a neighbour that drifts toward the
// target's lane visible directly: the relative y mixes the target's own lateral motion in, and
// a difference over steps is what a small LSTM learns slowly. The acceleration is the term
// MOBIL weighs a change by (a driver held up by a slower car decelerates before it changes
// lanes, Kesting et al. 2007). A step that the neighbour's observed history does not reach back
// to, and every step of an empty slot, has all features zero (masked).
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "safelane/core/highway.hpp"
#include "safelane/prediction/dataset.hpp"
#include "safelane/prediction/predictor.hpp"

namespace safelane {

constexpr int kNeighbourSlots = 8;
/// presence, rel x, rel y, rel speed, lateral speed, offset from the target's lane centre,
/// longitudinal acceleration
constexpr int kNeighbourFeatureCount = 7;
enum class NeighbourSlot : int {
  kLeader = 0,
  kFollower = 1,
  kLeftLeader = 2,
  kLeftFollower = 3,
  kRightLeader = 4,
  kRightFollower = 5,
  kLeftSecondLeader = 6,   ///< the second-nearest vehicle ahead in the lane to the left
  kRightSecondLeader = 7,  ///< the second-nearest vehicle ahead in the lane to the right
};
inline const std::array<const char*, kNeighbourSlots>& NeighbourSlotNames() {
  static const std::array<const char*, kNeighbourSlots> names = {
      "leader",       "follower",       "left_leader",        "left_follower",
      "right_leader", "right_follower", "left_second_leader", "right_second_leader"};
  return names;
}
/// The feature names, in the layout's order (written to and checked in the model file).
inline const std::array<const char*, kNeighbourFeatureCount>& NeighbourFeatureNames() {
  static const std::array<const char*, kNeighbourFeatureCount> names = {
      "present", "rel_x_m", "rel_y_m", "rel_speed_mps", "lateral_speed_mps", "lane_offset_m", "accel_mps2"};
  return names;
}
/// Which features change sign in the mirror image y -> -y (AppendMirrorImages).
constexpr std::array<bool, kNeighbourFeatureCount> kNeighbourFeatureMirrored = {false, false, true, false, true, true, false};
/// The fixed scales dividing the features for the network input (presence unscaled): 50 m,
/// a lane width of 3.5 m, 5 m/s, 1 m/s (a lane change's lateral speed), 3.5 m, 2 m/s^2 (IDM's
/// comfortable deceleration, Treiber et al. 2000: 1.67 m/s^2); masked entries stay zero.
constexpr std::array<double, kNeighbourFeatureCount> kNeighbourInputScale = {1.0, 50.0, 3.5, 5.0, 1.0, 3.5, 2.0};

struct NeighbourGridOptions {
  double ahead_m = 100.0;  ///< leaders: 0 < dx <= ahead_m
  double behind_m = 50.0;  ///< followers: -behind_m <= dx <= 0
  void Validate(const std::string& prefix = "neighbours") const;

  /// Every field by name, once (safelane/core/fields.hpp).
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("ahead_m", s.ahead_m);
    v("behind_m", s.behind_m);
  }
};

/// A possible neighbour: its sample at the target's present and how many steps of the target's
/// grid its history covers: present[-(observed_steps - 1)] .. present[0] are its samples at the
/// grid times present - (observed_steps - 1) period .. present. observed_steps < 1: ignored.
struct NeighbourCandidate {
  const HistorySample* present = nullptr;
  int observed_steps = 0;
};

/// The slot features of a target whose history is `target[0 .. steps-1]` (oldest first, last =
/// the present, on the grid), among `candidates` (the target itself must not be one), written
/// to out[(k * kNeighbourSlots + slot) * kNeighbourFeatureCount + feature], k = 0 oldest.
/// Returns the slot of every candidate (-1 = in none) when `slots` is given.
void NeighbourFeatures(const HistorySample* target, int steps, const std::vector<NeighbourCandidate>& candidates,
                       const Highway& highway, const NeighbourGridOptions& options, float* out,
                       std::vector<int>* slots = nullptr);

/// The neighbours of every predicted vehicle of a scene: all histories (of scene.agents and the
/// ego) resampled on each one's grid present - k period (ResampleHistory), how far back each was
/// observed, and the slot features of scene.agents[i] among all other vehicles of the scene.
class SceneNeighbours {
 public:
  SceneNeighbours(const PredictionScene& scene, int steps, double period_s);
  /// The resampled history of scene.agents[i] (what the networks' own features are computed from).
  const std::vector<HistorySample>& history(std::size_t i) const { return histories_[i]; }
  void Features(std::size_t i, const Highway& highway, const NeighbourGridOptions& options, float* out) const;

 private:
  int steps_;
  std::vector<std::vector<HistorySample>> histories_;  ///< scene.agents, then the ego
  std::vector<int> observed_;                          ///< grid steps within each observed history
  std::vector<double> present_t_;
};

/// Which samples of a data set's tracks are simultaneous: (scene, Frame_ID) -> the samples.
class FrameIndex {
 public:
  struct Entry {
    long long scene = 0;
    long frame = 0;
    int track = 0, sample = 0;
  };
  explicit FrameIndex(const Dataset& data);
  /// Over a reader's tracks at their full rate: Entry::sample is the index in NgsimTrack::records.
  FrameIndex(const std::vector<NgsimTrack>& tracks, double frame_period_s);
  /// The samples of all tracks at the frame of tracks[track].samples[sample] (itself included);
  /// only for an index over a Dataset.
  std::pair<const Entry*, const Entry*> At(int track, int sample) const;
  /// The samples of all tracks at `frame` of recording `scene`.
  std::pair<const Entry*, const Entry*> AtFrame(long long scene, long frame) const;

 private:
  void Sort();
  const Dataset* data_ = nullptr;
  std::vector<Entry> entries_;  ///< sorted by scene, frame, track
};

/// The slot features of window (track, present) with `steps` of history among the other
/// tracks of the same frame: the same function as the predictors use (NeighbourFeatures).
void WindowNeighbourFeatures(const Dataset& data, const FrameIndex& index, int track, int present, int steps,
                             const NeighbourGridOptions& options, float* out);

}  // namespace safelane
