#include "safelane/prediction/evaluation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace safelane {

namespace {

// The history of window (track, present) as an agent whose present is at t = 0.
AgentHistory WindowAgent(const ProcessedTrack& t, int present, int steps) {
  AgentHistory a;
  a.id = t.vehicle_id;
  a.geometry = t.geometry;
  const int first = std::max(0, present + 1 - steps);
  const double t0 = t.samples[present].state.t_s;
  for (int k = first; k <= present; ++k) {
    HistorySample s = t.samples[k];
    s.state.t_s -= t0;
    a.samples.push_back(s);
  }
  return a;
}

std::vector<LaneChangeIntention> Intentions(const Predictor& p, const Dataset& d, const std::vector<std::pair<int, int>>& at,
                                            int batch) {
  std::vector<LaneChangeIntention> out;
  for (std::size_t s = 0; s < at.size(); s += batch) {
    PredictionScene scene;
    scene.highway = Highway(d.options.highway);
    for (std::size_t i = s; i < std::min(at.size(), s + batch); ++i)
      scene.agents.push_back(WindowAgent(d.tracks[at[i].first], at[i].second, d.options.history_steps));
    const auto r = p.PredictIntentions(scene);
    out.insert(out.end(), r.begin(), r.end());
  }
  return out;
}

Manoeuvre ArgMax(const LaneChangeIntention& i) {
  if (i.left > i.keep && i.left >= i.right) return Manoeuvre::kLeft;
  if (i.right > i.keep && i.right > i.left) return Manoeuvre::kRight;
  return Manoeuvre::kKeep;
}

}  // namespace

EvaluationSums& EvaluationSums::operator+=(const EvaluationSums& b) {
  if (squared_error_m2.size() != b.squared_error_m2.size() || has_intention != b.has_intention ||
      leads.size() != b.leads.size())
    throw std::invalid_argument("evaluation sums of different horizons or intention lead times");
  for (std::size_t i = 0; i < leads.size(); ++i)
    if (leads[i].lead_time_s != b.leads[i].lead_time_s)
      throw std::invalid_argument("evaluation sums of different intention lead times");
  samples += b.samples;
  for (std::size_t k = 0; k < squared_error_m2.size(); ++k) squared_error_m2[k] += b.squared_error_m2[k];
  ade_sum_m += b.ade_sum_m;
  fde_sum_m += b.fde_sum_m;
  keep_samples += b.keep_samples;
  keep_as_left += b.keep_as_left;
  keep_as_right += b.keep_as_right;
  for (std::size_t i = 0; i < leads.size(); ++i) {
    Lead& a = leads[i];
    const Lead& c = b.leads[i];
    a.left_changes += c.left_changes;
    a.right_changes += c.right_changes;
    a.changes_as_left += c.changes_as_left;
    a.changes_as_right += c.changes_as_right;
    a.true_left += c.true_left;
    a.true_right += c.true_right;
  }
  return *this;
}

EvaluationResult FinishEvaluation(const EvaluationSums& sums, const std::vector<double>& horizons_s, double period) {
  EvaluationResult r;
  r.sums = sums;
  r.horizons_s = horizons_s;
  r.samples = sums.samples;
  const int N = static_cast<int>(sums.squared_error_m2.size());
  const double n = std::max<double>(1, r.samples);
  for (double h : horizons_s) {
    const int k = std::clamp(static_cast<int>(std::lround(h / period)) - 1, 0, std::max(0, N - 1));
    r.rmse_m.push_back(N > 0 ? std::sqrt(sums.squared_error_m2[k] / n) : 0.0);
  }
  r.ade_m = sums.ade_sum_m / n;
  r.fde_m = sums.fde_sum_m / n;
  r.has_intention = sums.has_intention;
  auto ratio = [](long a, long b) { return b > 0 ? static_cast<double>(a) / b : 0.0; };
  for (const EvaluationSums::Lead& l : sums.leads) {
    IntentionMetrics m;
    m.lead_time_s = l.lead_time_s;
    m.left_changes = l.left_changes;
    m.right_changes = l.right_changes;
    m.keep_samples = sums.keep_samples;
    m.samples = m.keep_samples + l.left_changes + l.right_changes;
    const long correct = (sums.keep_samples - sums.keep_as_left - sums.keep_as_right) + l.true_left + l.true_right;
    m.accuracy = ratio(correct, m.samples);
    m.precision_left = ratio(l.true_left, sums.keep_as_left + l.changes_as_left);
    m.recall_left = ratio(l.true_left, l.left_changes);
    m.precision_right = ratio(l.true_right, sums.keep_as_right + l.changes_as_right);
    m.recall_right = ratio(l.true_right, l.right_changes);
    r.intention.push_back(m);
  }
  return r;
}

namespace {

// A track is in the shard by its vehicle id (non-negative remainder).
bool InShard(const Dataset& d, int track, const EvaluationOptions& o) {
  const int id = d.tracks[track].vehicle_id;
  return ((id % o.shard_count) + o.shard_count) % o.shard_count == o.shard_index;
}

// The trajectory errors of every window of the split and shard, predicted in batches of
// o.batch_agents, or, for a predictor that looks at neighbours, in scenes of one frame each
// with every vehicle observed at it: squared error per horizon step, ADE and FDE sums.
void AccumulateTrajectoryErrors(const Predictor& predictor, const Dataset& d, int split, const EvaluationOptions& o,
                                EvaluationSums& sums) {
  const int H = d.options.history_steps, N = d.options.future_steps;
  std::vector<double> times(N);
  for (int k = 0; k < N; ++k) times[k] = (k + 1) * d.options.sample_period_s();
  std::unique_ptr<FrameIndex> index;
  if (o.interacting_only || predictor.uses_neighbours()) index = std::make_unique<FrameIndex>(d);
  std::vector<int> windows;
  for (int w : d.Select(split, true, false))
    if (InShard(d, d.windows[w].track, o) && (!o.interacting_only || InteractingWindow(d, *index, w, o.interacting_ahead_m)))
      windows.push_back(w);
  sums.squared_error_m2.assign(N, 0.0);
  const Highway highway(d.options.highway);
  std::vector<VehicleTrack> pred(windows.size());
  if (!predictor.uses_neighbours()) {
    for (std::size_t s = 0; s < windows.size(); s += o.batch_agents) {
      PredictionScene scene;
      scene.highway = highway;
      const std::size_t e = std::min(windows.size(), s + o.batch_agents);
      for (std::size_t i = s; i < e; ++i) {
        const Window& w = d.windows[windows[i]];
        scene.agents.push_back(WindowAgent(d.tracks[w.track], w.present, H));
      }
      std::vector<VehicleTrack> p = predictor.PredictAll(scene, times);
      for (std::size_t i = s; i < e; ++i) pred[i] = std::move(p[i - s]);
    }
  } else {
    // Windows of one frame together (their order is kept for the sums below).
    std::vector<std::size_t> order(windows.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    const auto key = [&](std::size_t i) {
      const Window& w = d.windows[windows[i]];
      const ProcessedTrack& t = d.tracks[w.track];
      return std::make_pair(t.scene, t.frames[w.present]);
    };
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return key(a) < key(b); });
    for (std::size_t s = 0; s < order.size();) {
      std::size_t e = s;
      while (e < order.size() && key(order[e]) == key(order[s])) ++e;
      PredictionScene scene;
      scene.highway = highway;
      std::vector<int> in_scene;
      for (std::size_t i = s; i < e; ++i) {
        const Window& w = d.windows[windows[order[i]]];
        scene.agents.push_back(WindowAgent(d.tracks[w.track], w.present, H));
        in_scene.push_back(w.track);
      }
      const Window& w0 = d.windows[windows[order[s]]];
      const auto range = index->At(w0.track, w0.present);
      for (const FrameIndex::Entry* n = range.first; n != range.second; ++n)
        if (std::find(in_scene.begin(), in_scene.end(), n->track) == in_scene.end())
          scene.agents.push_back(WindowAgent(d.tracks[n->track], n->sample, H));
      std::vector<VehicleTrack> p = predictor.PredictAll(scene, times);
      for (std::size_t i = s; i < e; ++i) pred[order[i]] = std::move(p[i - s]);
      s = e;
    }
  }
  for (std::size_t i = 0; i < windows.size(); ++i) {
    const Window& w = d.windows[windows[i]];
    const ProcessedTrack& t = d.tracks[w.track];
    const TrajectoryPoint& p0 = t.samples[w.present].state;
    const Trajectory& tr = pred[i].trajectory;
    const AgentHistory history = WindowAgent(t, w.present, H);
    const TrajectoryPoint& present = history.present().state;
    double sum = 0;
    for (int k = 0; k < N; ++k) {
      const TrajectoryPoint& truth = t.samples[w.present + 1 + k].state;
      const double ex = tr[k].x_m - (truth.x_m - p0.x_m + present.x_m);
      const double ey = tr[k].y_m - (truth.y_m - p0.y_m + present.y_m);
      const double e2 = ex * ex + ey * ey;
      sums.squared_error_m2[k] += e2;
      sum += std::sqrt(e2);
      if (k == N - 1) sums.fde_sum_m += std::sqrt(e2);
    }
    sums.ade_sum_m += sum / N;
    if (o.on_window) {
      WindowForecast f;
      f.vehicle_id = t.vehicle_id;
      f.frame = t.frames[w.present];
      f.split = t.split;
      f.present = present;
      // The features the network predictors compute from this history (ResampleHistory keeps
      // samples that lie on the grid as they are).
      const std::vector<HistorySample> h = ResampleHistory(history, H, d.options.sample_period_s());
      f.features.resize(static_cast<std::size_t>(H) * kFeatureCount);
      HistoryFeatures(h.data(), H, highway, f.features.data());
      f.truth_m.resize(2 * N);
      f.forecast_m.resize(2 * N);
      for (int k = 0; k < N; ++k) {
        const TrajectoryPoint& truth = t.samples[w.present + 1 + k].state;
        f.truth_m[2 * k] = truth.x_m - p0.x_m;
        f.truth_m[2 * k + 1] = truth.y_m - p0.y_m;
        f.forecast_m[2 * k] = tr[k].x_m - present.x_m;
        f.forecast_m[2 * k + 1] = tr[k].y_m - present.y_m;
      }
      o.on_window(f);
    }
  }
  sums.samples = static_cast<long>(windows.size());
}

// The intention head's counts: lane-keeping samples (label known, no crossing within the margin
// either side) classified as changes, and at each lead time before a real change the predicted
// manoeuvre against the true one.
void AccumulateIntentionCounts(const Predictor& predictor, const Dataset& d, int split, const EvaluationOptions& o,
                               EvaluationSums& sums) {
  const int H = d.options.history_steps;
  const double period = d.options.sample_period_s();
  std::vector<std::pair<int, int>> keep;
  for (const Window& w : d.windows) {
    if (split >= 0 && static_cast<int>(d.tracks[w.track].split) != split) continue;
    if (!InShard(d, w.track, o)) continue;
    if (!w.label_known || w.label != Manoeuvre::kKeep) continue;
    if (w.time_to_change_s >= 0 && w.time_to_change_s <= o.keep_margin_s) continue;
    if (w.time_since_change_s >= 0 && w.time_since_change_s <= o.keep_margin_s) continue;
    keep.emplace_back(w.track, w.present);
  }
  for (const auto& p : Intentions(predictor, d, keep, o.batch_agents)) {
    const Manoeuvre m = ArgMax(p);
    sums.keep_as_left += m == Manoeuvre::kLeft;
    sums.keep_as_right += m == Manoeuvre::kRight;
  }
  sums.keep_samples = static_cast<long>(keep.size());
  for (double lead : o.lead_times_s) {
    std::vector<std::pair<int, int>> at;
    std::vector<Manoeuvre> truth;
    for (std::size_t ti = 0; ti < d.tracks.size(); ++ti) {
      const ProcessedTrack& t = d.tracks[ti];
      if (split >= 0 && static_cast<int>(t.split) != split) continue;
      if (!InShard(d, static_cast<int>(ti), o)) continue;
      for (const LaneChange& c : t.changes) {
        const double when = c.time_s - lead;
        int idx = -1;
        for (int k = 0; k < static_cast<int>(t.samples.size()); ++k)
          if (t.samples[k].state.t_s <= when + 1e-6) idx = k;
        if (idx < H - 1 || t.samples[idx].state.t_s < when - period - 1e-6) continue;
        at.emplace_back(static_cast<int>(ti), idx);
        truth.push_back(c.direction);
      }
    }
    const std::vector<LaneChangeIntention> pred = Intentions(predictor, d, at, o.batch_agents);
    EvaluationSums::Lead l;
    l.lead_time_s = lead;
    for (std::size_t i = 0; i < at.size(); ++i) {
      const Manoeuvre p = ArgMax(pred[i]);
      (truth[i] == Manoeuvre::kLeft ? l.left_changes : l.right_changes)++;
      l.changes_as_left += p == Manoeuvre::kLeft;
      l.changes_as_right += p == Manoeuvre::kRight;
      if (p == truth[i]) (p == Manoeuvre::kLeft ? l.true_left : l.true_right)++;
    }
    sums.leads.push_back(l);
  }
}

}  // namespace

bool InteractingWindow(const Dataset& d, const FrameIndex& index, int window, double ahead_m) {
  const Window& w = d.windows.at(window);
  const ProcessedTrack& t = d.tracks[w.track];
  const double period = d.options.sample_period_s(), t0 = t.samples[w.present].state.t_s;
  const double horizon = d.options.future_steps * period;
  const Highway highway(d.options.highway);
  const auto range = index.At(w.track, w.present);
  for (const FrameIndex::Entry* n = range.first; n != range.second; ++n) {
    if (n->track == w.track) continue;
    const ProcessedTrack& o = d.tracks[n->track];
    for (const LaneChange& c : o.changes) {
      if (!(c.time_s > t0 + 1e-9 && c.time_s <= t0 + horizon + 1e-9)) continue;
      const int k = static_cast<int>(std::ceil((c.time_s - t0) / period - 1e-9));  // first sample at or after the crossing
      const std::size_t ti = static_cast<std::size_t>(w.present + k), oi = static_cast<std::size_t>(n->sample + k);
      if (ti >= t.samples.size() || oi >= o.samples.size()) continue;
      const TrajectoryPoint& a = t.samples[ti].state;
      const TrajectoryPoint& b = o.samples[oi].state;
      const int lane = highway.LaneAt(a.y_m);
      const double dx = b.x_m - a.x_m;
      if (lane != 0 && highway.LaneAt(b.y_m) == lane && dx > 0.0 && dx <= ahead_m) return true;
    }
  }
  return false;
}

EvaluationResult Evaluate(const Predictor& predictor, const Dataset& d, int split, const EvaluationOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  if (o.shard_count < 1 || o.shard_index < 0 || o.shard_index >= o.shard_count)
    throw std::invalid_argument("Evaluate: shard " + std::to_string(o.shard_index) + " of " + std::to_string(o.shard_count));
  EvaluationSums sums;
  AccumulateTrajectoryErrors(predictor, d, split, o, sums);
  sums.has_intention = predictor.has_intention();
  if (sums.has_intention) AccumulateIntentionCounts(predictor, d, split, o, sums);
  EvaluationResult r = FinishEvaluation(sums, o.horizons_s, d.options.sample_period_s());
  r.model = predictor.name();
  r.split = split < 0 ? "all" : ToString(static_cast<Split>(split));
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

std::string EvaluationToJsonText(const EvaluationResult& r) {
  nlohmann::json j = {{"model", r.model}, {"split", r.split}, {"samples", r.samples}, {"horizons_s", r.horizons_s},
                      {"rmse_m", r.rmse_m}, {"ade_m", r.ade_m}, {"fde_m", r.fde_m}, {"wall_time_s", r.seconds}};
  if (r.has_intention) {
    nlohmann::json in = {{"lead_times_s", nlohmann::json::array()}};
    for (const auto& m : r.intention) {
      in["lead_times_s"].push_back(m.lead_time_s);
      in["accuracy"].push_back(m.accuracy);
      in["precision_left"].push_back(m.precision_left);
      in["recall_left"].push_back(m.recall_left);
      in["precision_right"].push_back(m.precision_right);
      in["recall_right"].push_back(m.recall_right);
      in["samples"].push_back(m.samples);
      in["left_changes"].push_back(m.left_changes);
      in["right_changes"].push_back(m.right_changes);
      in["keep_samples"].push_back(m.keep_samples);
    }
    j["intention"] = in;
  }
  return j.dump();
}

std::string WindowForecastCsvHeader(int history_steps, int future_steps) {
  std::string h = "vehicle_id,frame,split,x_m,y_m,heading_rad,speed_mps,accel_mps2";
  for (int k = 0; k < history_steps; ++k)
    for (const char* name : FeatureNames()) h += ",f" + std::to_string(k) + "_" + name;
  for (const char* what : {"true", "pred"})
    for (int k = 1; k <= future_steps; ++k) {
      const std::string n = std::to_string(k);
      h += std::string(",") + what + "_dx" + n + "_m," + what + "_dy" + n + "_m";
    }
  return h + "\n";
}

void AppendWindowForecastCsv(const WindowForecast& f, std::string& out) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%d,%ld,", f.vehicle_id, f.frame);
  out += buf;
  out += ToString(f.split);
  for (double v : {f.present.x_m, f.present.y_m, f.present.heading_rad, f.present.speed_mps, f.present.accel_mps2}) {
    std::snprintf(buf, sizeof buf, ",%.17g", v);
    out += buf;
  }
  for (float v : f.features) {
    std::snprintf(buf, sizeof buf, ",%.9g", static_cast<double>(v));
    out += buf;
  }
  for (const std::vector<double>* values : {&f.truth_m, &f.forecast_m})
    for (double v : *values) {
      std::snprintf(buf, sizeof buf, ",%.9g", v);
      out += buf;
    }
  out += '\n';
}

std::string FormatEvaluationTable(const EvaluationResult& r) {
  std::ostringstream os;
  char buf[256];
  std::snprintf(buf, sizeof buf, "model %s, split %s, %ld samples\n", r.model.c_str(), r.split.c_str(), r.samples);
  os << buf << "| horizon [s] |";
  for (double h : r.horizons_s) {
    std::snprintf(buf, sizeof buf, " %5.1f |", h);
    os << buf;
  }
  os << " ADE [m] | FDE [m] |\n|---|";
  for (std::size_t i = 0; i < r.horizons_s.size(); ++i) os << "---|";
  os << "---|---|\n| RMSE [m] |";
  for (double v : r.rmse_m) {
    std::snprintf(buf, sizeof buf, " %5.2f |", v);
    os << buf;
  }
  std::snprintf(buf, sizeof buf, " %5.2f | %5.2f |\n", r.ade_m, r.fde_m);
  os << buf;
  if (r.has_intention) {
    os << "| lead time [s] | samples (left/right/keep) | accuracy | precision left | recall left | precision right | recall right |\n"
          "|---|---|---|---|---|---|---|\n";
    for (const auto& m : r.intention) {
      std::snprintf(buf, sizeof buf, "| %.0f | %ld (%ld/%ld/%ld) | %.3f | %.3f | %.3f | %.3f | %.3f |\n", m.lead_time_s, m.samples,
                    m.left_changes, m.right_changes, m.keep_samples, m.accuracy, m.precision_left, m.recall_left,
                    m.precision_right, m.recall_right);
      os << buf;
    }
  }
  return os.str();
}

}  // namespace safelane
