#include "safelane/prediction/neighbour_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "safelane/core/error.hpp"

namespace safelane {

void NeighbourGridOptions::Validate(const std::string& prefix) const {
  detail::RequirePositive(ahead_m, prefix + ".ahead_m");
  detail::RequirePositive(behind_m, prefix + ".behind_m");
}

void NeighbourFeatures(const HistorySample* target, int steps, const std::vector<NeighbourCandidate>& candidates,
                       const Highway& highway, const NeighbourGridOptions& options, float* out, std::vector<int>* slots) {
  if (steps < 1) throw std::invalid_argument("NeighbourFeatures: steps must be at least 1");
  std::fill(out, out + static_cast<std::size_t>(steps) * kNeighbourSlots * kNeighbourFeatureCount, 0.0f);
  const TrajectoryPoint& p0 = target[steps - 1].state;
  int own = highway.LaneAt(p0.y_m);
  if (own == 0) own = highway.NearestLane(p0.y_m);
  const double own_centre_y = highway.LaneCenterY(own);
  std::array<int, kNeighbourSlots> chosen;
  std::array<double, kNeighbourSlots> distance;
  chosen.fill(-1);
  distance.fill(std::numeric_limits<double>::infinity());
  if (slots) slots->assign(candidates.size(), -1);
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const NeighbourCandidate& n = candidates[c];
    if (n.observed_steps < 1 || !n.present) continue;
    const TrajectoryPoint& q = n.present->state;
    const int lane = highway.LaneAt(q.y_m);
    if (lane == 0) continue;  // off the road
    int first;                // the lane's leader slot
    if (lane == own) first = static_cast<int>(NeighbourSlot::kLeader);
    else if (lane == own + 1) first = static_cast<int>(NeighbourSlot::kLeftLeader);
    else if (lane == own - 1) first = static_cast<int>(NeighbourSlot::kRightLeader);
    else continue;
    const double dx = q.x_m - p0.x_m;
    int slot;
    if (dx > 0.0 && dx <= options.ahead_m) slot = first;
    else if (dx <= 0.0 && dx >= -options.behind_m) slot = first + 1;
    else continue;
    // The adjacent lanes' leaders keep the runner-up in their second-leader slot.
    const int second = slot == static_cast<int>(NeighbourSlot::kLeftLeader)    ? static_cast<int>(NeighbourSlot::kLeftSecondLeader)
                       : slot == static_cast<int>(NeighbourSlot::kRightLeader) ? static_cast<int>(NeighbourSlot::kRightSecondLeader)
                                                                               : -1;
    if (std::abs(dx) < distance[slot]) {
      if (second >= 0) {
        distance[second] = distance[slot];
        chosen[second] = chosen[slot];
      }
      distance[slot] = std::abs(dx);
      chosen[slot] = static_cast<int>(c);
    } else if (second >= 0 && std::abs(dx) < distance[second]) {
      distance[second] = std::abs(dx);
      chosen[second] = static_cast<int>(c);
    }
  }
  for (int s = 0; s < kNeighbourSlots; ++s) {
    if (chosen[s] < 0) continue;
    const NeighbourCandidate& n = candidates[chosen[s]];
    if (slots) (*slots)[chosen[s]] = s;
    const int observed = std::min(n.observed_steps, steps);
    for (int k = steps - observed; k < steps; ++k) {
      const HistorySample& o = n.present[k - (steps - 1)];
      const TrajectoryPoint& p = target[k].state;
      float* f = out + (static_cast<std::size_t>(k) * kNeighbourSlots + s) * kNeighbourFeatureCount;
      f[0] = 1.0f;
      f[1] = static_cast<float>(o.state.x_m - p.x_m);
      f[2] = static_cast<float>(o.state.y_m - p.y_m);
      f[3] = static_cast<float>(o.state.speed_mps - p.speed_mps);
      f[4] = static_cast<float>(o.state.speed_mps * std::sin(o.state.heading_rad));
      f[5] = static_cast<float>(o.state.y_m - own_centre_y);
      f[6] = static_cast<float>(o.state.accel_mps2);
    }
  }
}

SceneNeighbours::SceneNeighbours(const PredictionScene& scene, int steps, double period_s) : steps_(steps) {
  const std::size_t n = scene.agents.size() + (scene.ego ? 1 : 0);
  histories_.reserve(n);
  observed_.reserve(n);
  present_t_.reserve(n);
  const auto add = [&](const AgentHistory& a) {
    if (a.samples.empty()) throw std::invalid_argument("vehicle " + std::to_string(a.id) + " has an empty history");
    histories_.push_back(ResampleHistory(a, steps, period_s));
    // Grid steps at or after the oldest observed sample (ResampleHistory extrapolates before it).
    const double first = a.samples.front().state.t_s, present = a.present().state.t_s;
    const double span = present - first;
    observed_.push_back(std::min(steps, 1 + static_cast<int>(std::floor(span / period_s + 1e-6))));
    present_t_.push_back(present);
  };
  for (const AgentHistory& a : scene.agents) add(a);
  if (scene.ego) add(*scene.ego);
}

void SceneNeighbours::Features(std::size_t target, const Highway& highway, const NeighbourGridOptions& options, float* out) const {
  std::vector<NeighbourCandidate> candidates;
  candidates.reserve(histories_.size());
  // Only vehicles observed at the target's present (the closed loop observes all at one instant;
  // a tolerance of 1 ms for the rounding of times).
  constexpr double kSameInstant_s = 1e-3;
  for (std::size_t i = 0; i < histories_.size(); ++i) {
    if (i == target || std::abs(present_t_[i] - present_t_[target]) > kSameInstant_s) continue;
    candidates.push_back({&histories_[i].back(), observed_[i]});
  }
  NeighbourFeatures(histories_[target].data(), steps_, candidates, highway, options, out);
}

FrameIndex::FrameIndex(const Dataset& data) : data_(&data) {
  for (std::size_t t = 0; t < data.tracks.size(); ++t) {
    const ProcessedTrack& tr = data.tracks[t];
    for (std::size_t k = 0; k < tr.frames.size(); ++k)
      entries_.push_back({tr.scene, tr.frames[k], static_cast<int>(t), static_cast<int>(k)});
  }
  Sort();
}

FrameIndex::FrameIndex(const std::vector<NgsimTrack>& tracks, double frame_period_s) {
  for (std::size_t t = 0; t < tracks.size(); ++t) {
    const long long scene = RecordingScene(tracks[t], frame_period_s);
    for (std::size_t k = 0; k < tracks[t].records.size(); ++k)
      entries_.push_back({scene, tracks[t].records[k].frame, static_cast<int>(t), static_cast<int>(k)});
  }
  Sort();
}

void FrameIndex::Sort() {
  std::sort(entries_.begin(), entries_.end(), [](const Entry& a, const Entry& b) {
    if (a.scene != b.scene) return a.scene < b.scene;
    if (a.frame != b.frame) return a.frame < b.frame;
    return a.track < b.track;
  });
}

std::pair<const FrameIndex::Entry*, const FrameIndex::Entry*> FrameIndex::At(int track, int sample) const {
  if (!data_) throw std::logic_error("FrameIndex::At(track, sample) needs an index over a Dataset");
  return AtFrame(data_->tracks[track].scene, data_->tracks[track].frames[sample]);
}

std::pair<const FrameIndex::Entry*, const FrameIndex::Entry*> FrameIndex::AtFrame(long long scene, long frame) const {
  const Entry key{scene, frame, 0, 0};
  const auto less = [](const Entry& a, const Entry& b) { return a.scene != b.scene ? a.scene < b.scene : a.frame < b.frame; };
  const auto r = std::equal_range(entries_.begin(), entries_.end(), key, less);
  return {entries_.data() + (r.first - entries_.begin()), entries_.data() + (r.second - entries_.begin())};
}

void WindowNeighbourFeatures(const Dataset& data, const FrameIndex& index, int track, int present, int steps,
                             const NeighbourGridOptions& options, float* out) {
  const ProcessedTrack& tr = data.tracks[track];
  if (present + 1 < steps) throw std::logic_error("window without a full history");
  std::vector<NeighbourCandidate> candidates;
  const auto range = index.At(track, present);
  for (const FrameIndex::Entry* e = range.first; e != range.second; ++e) {
    if (e->track == track) continue;
    // Tracks are unbroken (consecutive frames), so the samples before this one are the grid's.
    candidates.push_back({&data.tracks[e->track].samples[e->sample], std::min(steps, e->sample + 1)});
  }
  NeighbourFeatures(&tr.samples[present + 1 - steps], steps, candidates, Highway(data.options.highway), options, out);
}

}  // namespace safelane
