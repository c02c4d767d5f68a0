// `safelane analyze lane-changes` and `safelane analyze gap-sweep` (docs/lane-change-analysis.md).
//
// lane-changes: detects every human lane change of an NGSIM data set (the metric per-vehicle
// subset directory, or the official export CSV), re-plans each with the toolkit's planner from
// the human's start state, tracks the plan with the MPC on the CVODE plant, prints a table and
// writes JSON {"lane_changes", "human", "planned", "tracking_error_m", fractions, "records",
// provenance}; figures (distributions, overlaid examples) by scripts/plot_analysis.py.
// Tracks are processed in worker processes (--jobs; Ipopt is not thread-safe), results merged
// in track order, so the output does not depend on --jobs.
//
// lc-planner: the learned lane-change planner and the cubic planner against the drivers on one
// split of the lane changes (analysis/learned_planner_comparison.hpp); a table and JSON
// {"summary": {"driver", "cubic", "lstm": {figure: {"mean", "ci95", "median"}}}, "records", ...}.
//
// gap-sweep: target-lane lead / lag gap and current-lane leader gap x relative speed; JSON with
// one cell per case and heat maps.
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "experiment/worker_processes.hpp"
#include "safelane/analysis/planner_vs_drivers.hpp"
#include "safelane/analysis/gap_sweep.hpp"
#include "safelane/analysis/lane_change_detection.hpp"
#include "safelane/analysis/learned_planner_comparison.hpp"
#include "analysis/lane_change_report.hpp"
#include "safelane/core/error.hpp"
#include "safelane/core/io.hpp"
#include "safelane/core/version.hpp"
#include "safelane/prediction/model.hpp"
#include "safelane/prediction/ngsim.hpp"

namespace safelane::cli {

namespace {

namespace fs = std::filesystem;

struct LaneChangeOptions {
  std::string data;
  std::string json_path;
  std::string out_dir;
  int jobs = 1;
  int max_tracks = 0;        ///< 0 = all
  int examples = 6;          ///< records that keep their sampled paths (for the overlay figure)
  double smoothing_window_s = 2.1;
  int smoothing_order = 3;
  double threshold_mps = 0.15;
  bool closed_loop = true;
  bool plot = true;
  bool quiet = false;
};

struct LcPlannerCliOptions {
  std::string data, model = "lc-planner-ngsim", json_path;
  std::string split = "test";
  int examples = 6;  ///< records that keep their sampled profiles
  bool quiet = false;
};

struct GapSweepCliOptions {
  std::string json_path;
  std::string out_dir;
  double ego_speed_mps = 25.0;
  std::vector<double> gaps_m;
  std::vector<double> relative_speeds_mps;
  std::vector<std::string> sweeps;
  bool plot = true;
  bool quiet = false;
};


// The plotting script, found as every project script is (FindSourceFile).
std::string FindPlotScript() { return FindSourceFile("scripts/plot_analysis.py"); }

std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

void Plot(const std::string& kind, const std::string& json_path, const std::string& out_dir, bool quiet) {
  const std::string script = FindPlotScript();
  if (script.empty()) {
    std::cerr << "safelane: scripts/plot_analysis.py not found (set SAFELANE_SOURCE_DIR): no figures\n";
    return;
  }
  const std::string cmd = "/usr/bin/python3 " + Quote(script) + " " + kind + " " + Quote(json_path) + " --out " + Quote(out_dir);
  if (!quiet) std::cout << "plotting: " << cmd << "\n";
  std::fflush(nullptr);
  const int rc = std::system(cmd.c_str());
  if (rc != 0) std::cerr << "safelane: plotting failed (status " << rc << "); the JSON is complete\n";
}

std::string OutDir(const std::string& out_dir, const std::string& json_path) {
  if (!out_dir.empty()) return out_dir;
  const fs::path parent = fs::path(json_path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

std::vector<NgsimTrack> ReadData(const std::string& data) {
  std::error_code ec;
  if (fs::is_regular_file(data, ec)) return ReadOfficialTracks(data);
  if (!fs::is_directory(data, ec)) throw InputError(data, 0, "no such file or directory");
  return ReadSubsetDirectory(data);
}

// One track: its changes as records (with paths), and the detector's counts. One JSON line.
nlohmann::json AnalyseTrack(std::size_t index, const NgsimTrack& t, const LaneChangeDetectorOptions& det,
                            const LaneChangeComparisonOptions& cmp) {
  nlohmann::json out = {{"track", index}, {"vehicle_id", t.vehicle_id}};
  try {
    const LateralTrack lt = ToLateralTrack(t);
    const DetectionResult d = DetectLaneChanges(lt, det);
    out["crossings"] = d.crossings;
    out["dropped_at_track_end"] = d.dropped_at_track_end;
    out["dropped_small"] = d.dropped_small;
    nlohmann::json recs = nlohmann::json::array();
    for (const HumanLaneChange& h : d.changes) recs.push_back(LaneChangeRecordJson(h, ComparePlanned(lt, h, cmp), true));
    out["records"] = std::move(recs);
  } catch (const std::exception& e) {
    out["error"] = e.what();
  }
  return out;
}

std::map<std::size_t, nlohmann::json> RunWorkers(const std::vector<NgsimTrack>& tracks, int jobs,
                                                 const LaneChangeDetectorOptions& det, const LaneChangeComparisonOptions& cmp,
                                                 bool progress) {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = tracks.size();
  std::vector<int> todo(n);
  for (std::size_t i = 0; i < n; ++i) todo[i] = static_cast<int>(i);
  std::map<std::size_t, nlohmann::json> done;
  RunInWorkers(
      todo, jobs, [&](int i) { return AnalyseTrack(static_cast<std::size_t>(i), tracks[static_cast<std::size_t>(i)], det, cmp).dump() + "\n"; },
      [&](nlohmann::json j) {
        const std::size_t idx = j["track"].get<std::size_t>();
        done[idx] = std::move(j);
        if (progress) {
          const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          std::fprintf(stderr, "\r%zu/%zu tracks, %.0f s elapsed   ", done.size(), n, el);
        }
      });
  if (progress) std::fprintf(stderr, "\n");
  if (done.size() != n)
    throw std::runtime_error("only " + std::to_string(done.size()) + " of " + std::to_string(n) + " tracks reported");
  return done;
}

std::string Fmt(const nlohmann::json& v, int prec = 2) {
  if (!v.is_number()) return "-";
  std::ostringstream os;
  os << std::fixed << std::setprecision(prec) << v.get<double>();
  return os.str();
}

void PrintSummary(const nlohmann::json& s) {
  std::cout << "lane changes: " << s["lane_changes"] << " detected, " << s["planned_count"] << " planned ("
            << s["gap_rejected_with_leader_count"] << " rejected with the recorded leader and re-planned without), "
            << s["tracked_count"] << " tracked\n";
  std::cout << std::left << std::setw(9) << "" << std::right;
  for (const char* h : {"duration_s", "peak_lat_acc", "rms_lat_acc", "peak_lat_jerk"}) std::cout << std::setw(20) << h;
  std::cout << "\n" << std::left << std::setw(9) << "" << std::right;
  for (int k = 0; k < 4; ++k) std::cout << std::setw(20) << "median / p95";
  std::cout << "\n";
  for (const char* who : {"human", "planned", "tracked"}) {
    std::cout << std::left << std::setw(9) << who << std::right;
    for (const char* f : {"duration_s", "peak_lat_acc_mps2", "rms_lat_acc_mps2", "peak_lat_jerk_mps3"})
      std::cout << std::setw(20) << (Fmt(s[who][f]["median"]) + " / " + Fmt(s[who][f]["p95"]));
    std::cout << "\n";
  }
  const nlohmann::json& te = s["tracking_error_m"];
  std::cout << "tracking error lateral: RMS median " << Fmt(te["rms"]["median"], 3) << " m, p95 " << Fmt(te["rms"]["p95"], 3)
            << " m; max median " << Fmt(te["max"]["median"], 3) << " m, p95 " << Fmt(te["max"]["p95"], 3)
            << " m; heading RMS median " << Fmt(s["tracking_error_heading_rad"]["rms"]["median"], 4) << " rad\n";
  std::cout << "tracked changes that reached the target lane: " << s["tracking_reached_target_count"] << " of "
            << s["tracked_count"] << "; MPC steps not solved: " << s["mpc_not_solved_steps"] << " of " << s["mpc_steps"] << "\n";
  std::cout << "planned more comfortable (lower peak lat. acc. and jerk): " << Fmt(s["planned_more_comfortable_fraction"], 3)
            << "  (acc " << Fmt(s["planned_lower_peak_lat_acc_fraction"], 3) << ", jerk "
            << Fmt(s["planned_lower_peak_lat_jerk_fraction"], 3) << ")  planned faster: " << Fmt(s["planned_faster_fraction"], 3)
            << "\ntracked (simulated vehicle measured like the human) more comfortable: "
            << Fmt(s["tracked_more_comfortable_fraction"], 3) << "\n";
}

int RunLaneChanges(const LaneChangeOptions& o) {
  if (o.jobs < 1 || o.jobs > 64) throw InvalidParameter("--jobs", "must be in [1, 64]");
  if (o.max_tracks < 0) throw InvalidParameter("--max-tracks", "must be >= 0");
  if (o.examples < 0) throw InvalidParameter("--examples", "must be >= 0");
  LaneChangeDetectorOptions det;
  det.smoothing.half_window = static_cast<int>(std::lround(0.5 * (o.smoothing_window_s / 0.1 - 1.0)));
  det.smoothing.order = o.smoothing_order;
  det.lateral_speed_threshold_mps = o.threshold_mps;
  det.Validate("--smoothing-window-s/--smoothing-order/--threshold-mps");
  LaneChangeComparisonOptions cmp;
  cmp.closed_loop = o.closed_loop;
  cmp.smoothing = det.smoothing;
  cmp.Validate();

  std::vector<NgsimTrack> tracks = ReadData(o.data);
  if (o.max_tracks > 0 && static_cast<std::size_t>(o.max_tracks) < tracks.size()) tracks.resize(static_cast<std::size_t>(o.max_tracks));
  const auto t0 = std::chrono::steady_clock::now();
  const int jobs = std::max(1, std::min<int>(o.jobs, static_cast<int>(tracks.size())));
  const std::map<std::size_t, nlohmann::json> done =
      tracks.empty() ? std::map<std::size_t, nlohmann::json>{} : RunWorkers(tracks, jobs, det, cmp, !o.quiet && isatty(STDERR_FILENO));
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::vector<nlohmann::json> records;
  nlohmann::json errors = nlohmann::json::array();
  int crossings = 0, dropped_end = 0, dropped_small = 0;
  for (const auto& [i, j] : done) {
    if (j.contains("error")) {
      errors.push_back({{"vehicle_id", j["vehicle_id"]}, {"error", j["error"]}});
      continue;
    }
    crossings += j["crossings"].get<int>();
    dropped_end += j["dropped_at_track_end"].get<int>();
    dropped_small += j["dropped_small"].get<int>();
    for (const nlohmann::json& r : j["records"]) records.push_back(r);
  }
  for (std::size_t k = static_cast<std::size_t>(o.examples); k < records.size(); ++k) records[k].erase("paths");

  nlohmann::json out = SummariseLaneChanges(records);
  out["tracks"] = tracks.size();
  out["detector"] = {{"lane_crossings_after_dwell", crossings},
                     {"dropped_at_track_end", dropped_end},
                     {"dropped_small_displacement", dropped_small}};
  out["errors"] = errors;
  out["records"] = records;
  out["provenance"] = ProvenanceJson();
  out["settings"] = {
      {"data", o.data},
      {"max_tracks", o.max_tracks},
      {"jobs", jobs},
      {"smoothing", {{"filter", "savitzky-golay"}, {"half_window", det.smoothing.half_window}, {"order", det.smoothing.order},
                     {"window_s", 0.1 * (2 * det.smoothing.half_window + 1)}}},
      {"lateral_speed_threshold_mps", det.lateral_speed_threshold_mps},
      {"min_dwell_s", det.min_dwell_s},
      {"max_half_window_s", det.max_half_window_s},
      {"min_lateral_displacement_m", det.min_lateral_displacement_m},
      {"planner", {{"max_start_delay_s", cmp.planner.max_start_delay_s}, {"min_duration_s", cmp.planner.min_duration_s},
                   {"max_duration_s", cmp.planner.max_duration_s}, {"max_lateral_accel_mps2", cmp.planner.max_lateral_accel_mps2},
                   {"w_acc", cmp.planner.weights.lateral_accel_s3pm2}, {"w_jerk", cmp.planner.weights.lateral_jerk_s5pm2},
                   {"w_time", cmp.planner.weights.time_1ps}, {"algorithm", ToString(cmp.planner.algorithm)}}},
      {"closed_loop", o.closed_loop},
      {"mpc", {{"horizon_steps", cmp.mpc.horizon_steps}, {"step_s", cmp.mpc.step_s}, {"max_iter", cmp.mpc.ipopt.max_iter},
               {"max_wall_time_s", cmp.mpc.ipopt.max_wall_time_s},
               {"depends_on_wall_clock", cmp.mpc.ipopt.DependsOnWallClock()}}},
      {"plant", {{"period_s", cmp.plant.period_s}, {"vehicle", "bmw320i"}}},
      {"seed", nullptr}};
  out["wall_time_s"] = wall_s;
  WriteFileAtomically(o.json_path, [&](std::ostream& os) { os << out.dump(1) << '\n'; });
  if (!o.quiet) {
    PrintSummary(out);
    std::cout << "wrote " << o.json_path << " (" << tracks.size() << " tracks, " << std::fixed << std::setprecision(1)
              << wall_s << " s with " << jobs << " worker process(es))\n";
  }
  if (!errors.empty()) std::cerr << "safelane: " << errors.size() << " track(s) failed, listed under \"errors\"\n";
  if (o.plot) Plot("lane-changes", o.json_path, OutDir(o.out_dir, o.json_path), o.quiet);
  return errors.empty() ? kExitOk : kExitFailure;
}

nlohmann::json SummaryJson(const FigureSummary& f) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  return {{"mean", num(f.mean.mean)}, {"ci95", {num(f.mean.lower), num(f.mean.upper)}}, {"median", num(f.median)}};
}

nlohmann::json PlannerSummaryJson(const PlannerSummary& s) {
  return {{"count", s.count},
          {"lateral_rmse_vs_driver_m", SummaryJson(s.rmse_m)},
          {"duration_s", SummaryJson(s.duration_s)},
          {"peak_lat_acc_mps2", SummaryJson(s.peak_lat_acc_mps2)},
          {"rms_lat_acc_mps2", SummaryJson(s.rms_lat_acc_mps2)},
          {"peak_lat_jerk_mps3", SummaryJson(s.peak_lat_jerk_mps3)},
          {"safety_penalty_m2", SummaryJson(s.safety_penalty_m2)}};
}

nlohmann::json FiguresJson(const PlanFigures& f) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  if (!f.planned) return nullptr;
  return {{"lateral_rmse_vs_driver_m", num(f.rmse_m)}, {"duration_s", num(f.duration_s)},
          {"peak_lat_acc_mps2", num(f.peak_lat_acc_mps2)}, {"rms_lat_acc_mps2", num(f.rms_lat_acc_mps2)},
          {"peak_lat_jerk_mps3", num(f.peak_lat_jerk_mps3)}, {"safety_penalty_m2", num(f.safety_penalty_m2)}};
}

int RunLcPlannerCli(const LcPlannerCliOptions& o) {
  if (o.examples < 0) throw InvalidParameter("--examples", "must be >= 0");
  LearnedPlannerComparisonOptions c;
  c.split = o.split == "train" ? 0 : o.split == "validation" ? 1 : o.split == "test" ? 2 : -1;
  const std::string model_path = FindModelFile(o.model);
  const LstmLaneChangePlannerModel model = LoadLstmLaneChangePlanner(model_path);
  const std::vector<NgsimTrack> tracks = ReadData(o.data);
  const auto t0 = std::chrono::steady_clock::now();
  const LearnedPlannerComparison r = CompareLearnedPlanner(tracks, model, c);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json records = nlohmann::json::array();
  for (std::size_t i = 0; i < r.records.size(); ++i) {
    const LearnedPlannerRecord& x = r.records[i];
    nlohmann::json j = {{"vehicle_id", x.vehicle_id},   {"start_time_s", x.start_time_s},
                        {"direction", x.direction > 0 ? "left" : "right"},
                        {"lane_width_m", x.lane_width_m}, {"leader", x.leader},
                        {"cubic_status", x.cubic_status}, {"cubic_gap_rejected_with_leader", x.cubic_gap_rejected_with_leader},
                        {"driver", FiguresJson(x.driver)}, {"cubic", FiguresJson(x.cubic)}, {"lstm", FiguresJson(x.lstm)}};
    const auto margin = [&](const LearnedPlanMargin& m) {
      return nlohmann::json{{"margin_m", std::isfinite(m.margin_m) ? nlohmann::json(m.margin_m) : nlohmann::json(nullptr)},
                            {"critical_time_s", std::isfinite(m.critical_time_s) ? nlohmann::json(m.critical_time_s) : nlohmann::json(nullptr)}};
    };
    j["correction"] = {{"outcome", ToString(x.correction.outcome)},
                       {"start_delay_s", x.correction.start_delay_s},
                       {"delays_tried", x.correction.delays_tried},
                       {"undelayed", margin(x.correction.undelayed)},
                       {"cubic_status", x.correction.cubic ? nlohmann::json(ToString(x.correction.cubic->status)) : nlohmann::json(nullptr)}};
    j["driver_check"] = margin(x.driver_check);
    if (i < static_cast<std::size_t>(o.examples)) {
      nlohmann::json cy = nlohmann::json::array();
      for (double v : x.cubic_y_m) cy.push_back(std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr));
      j["profiles"] = {{"t_s", x.t_s}, {"driver_y_m", x.driver_y_m}, {"cubic_y_m", cy}, {"lstm_y_m", x.lstm_y_m}};
    }
    records.push_back(std::move(j));
  }
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json out = {
      {"split", o.split},
      {"lane_changes", r.changes},
      {"without_window", r.without_window},
      {"compared", r.records.size()},
      {"cubic_planned", r.cubic_planned},
      {"summary", {{"driver", PlannerSummaryJson(r.driver)}, {"cubic", PlannerSummaryJson(r.cubic)}, {"lstm", PlannerSummaryJson(r.lstm)}}},
      {"rmse_lstm_minus_cubic_m", {{"mean", num(r.rmse_lstm_minus_cubic_m.mean)},
                                   {"ci95", {num(r.rmse_lstm_minus_cubic_m.lower), num(r.rmse_lstm_minus_cubic_m.upper)}},
                                   {"pairs", r.rmse_lstm_minus_cubic_m.count}}},
      {"lstm_rmse_below_cubic_count", r.lstm_rmse_below_cubic},
      {"correction", {{"learned", r.correction_outcomes[0]}, {"learned-delayed", r.correction_outcomes[1]},
                      {"cubic-fallback", r.correction_outcomes[2]}, {"rejected", r.correction_outcomes[3]},
                      {"drivers_failing_the_check", r.driver_violations}}},
      {"records", records},
      {"provenance", ProvenanceJson()},
      {"settings", {{"data", o.data}, {"model", model_path}, {"model_name", model.name},
                    {"bootstrap", {{"resamples", c.bootstrap_resamples}, {"seed", c.bootstrap_seed}, {"coverage", c.coverage}}},
                    {"sample_step_s", c.sample_step_s},
                    {"smoothing", {{"filter", "savitzky-golay"}, {"half_window", c.data.detector.smoothing.half_window},
                                   {"order", c.data.detector.smoothing.order}}}}},
      {"wall_time_s", wall_s}};
  WriteFileAtomically(o.json_path, [&](std::ostream& os) { os << out.dump(1) << '\n'; });
  if (!o.quiet) {
    std::cout << "lane changes of the " << o.split << " split: " << r.changes << " detected, " << r.records.size()
              << " with a situation window; the cubic planned " << r.cubic_planned << "\n";
    std::cout << "mean [95 % bootstrap interval] (median)\n" << std::left << std::setw(8) << "" << std::right;
    for (const char* h : {"lateral RMSE m", "duration s", "peak lat acc", "RMS lat acc", "peak lat jerk"}) std::cout << std::setw(27) << h;
    std::cout << "\n";
    const auto cell = [](const FigureSummary& f) {
      return Fmt(nlohmann::json(f.mean.mean)) + " [" + Fmt(nlohmann::json(f.mean.lower)) + ", " + Fmt(nlohmann::json(f.mean.upper)) +
             "] (" + Fmt(nlohmann::json(f.median)) + ")";
    };
    for (const auto& [who, s] : {std::pair<const char*, const PlannerSummary*>{"driver", &r.driver}, {"cubic", &r.cubic}, {"lstm", &r.lstm}}) {
      std::cout << std::left << std::setw(8) << who << std::right;
      std::cout << std::setw(27) << (std::string(who) == "driver" ? std::string("-") : cell(s->rmse_m));
      for (const FigureSummary* f : {&s->duration_s, &s->peak_lat_acc_mps2, &s->rms_lat_acc_mps2, &s->peak_lat_jerk_mps3})
        std::cout << std::setw(27) << cell(*f);
      std::cout << "\n";
    }
    std::cout << "RMSE lstm - cubic (paired, " << r.rmse_lstm_minus_cubic_m.count << " changes): " << Fmt(nlohmann::json(r.rmse_lstm_minus_cubic_m.mean), 3)
              << " m [" << Fmt(nlohmann::json(r.rmse_lstm_minus_cubic_m.lower), 3) << ", "
              << Fmt(nlohmann::json(r.rmse_lstm_minus_cubic_m.upper), 3) << "]; lstm closer in " << r.lstm_rmse_below_cubic << "\n";
    std::cout << "safety penalty (loss term, m^2): driver " << cell(r.driver.safety_penalty_m2) << ", lstm "
              << cell(r.lstm.safety_penalty_m2) << "\n";
    std::cout << "rule-based check of the LSTM plans against the recorded leader: " << r.correction_outcomes[0] << " kept, "
              << r.correction_outcomes[1] << " delayed, " << r.correction_outcomes[2] << " replaced by the cubic, "
              << r.correction_outcomes[3] << " rejected; drivers' own changes failing the same check: " << r.driver_violations << "\n";
    std::cout << "wrote " << o.json_path << " (" << std::fixed << std::setprecision(1) << wall_s << " s)\n";
  }
  return kExitOk;
}

nlohmann::json CellJson(const GapSweepCell& c) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  return {{"sweep", c.sweep},
          {"gap_m", c.gap_m},
          {"relative_speed_mps", c.relative_speed_mps},
          {"accepted", c.accepted},
          {"status", c.status},
          {"start_delay_s", num(c.start_delay_s)},
          {"duration_s", num(c.duration_s)},
          {"time_to_complete_s", num(c.time_to_complete_s)},
          {"peak_lat_acc_mps2", num(c.peak_lat_acc_mps2)},
          {"max_rai_gap", num(c.max_rai_gap)},
          {"max_rai_field", num(c.max_rai_field)},
          {"min_safety_margin_m", num(c.min_safety_margin_m)}};
}

int RunGapSweepCli(const GapSweepCliOptions& o) {
  GapSweepOptions g;
  g.base.ego_speed_mps = o.ego_speed_mps;
  if (!o.gaps_m.empty()) g.gaps_m = o.gaps_m;
  if (!o.relative_speeds_mps.empty()) g.relative_speeds_mps = o.relative_speeds_mps;
  if (!o.sweeps.empty()) g.sweeps = o.sweeps;
  g.Validate("gap-sweep");
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<GapSweepCell> cells = RunGapSweep(g);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json out = {{"provenance", ProvenanceJson()}};
  auto veh = [](const SweepVehicle& v) {
    return nlohmann::json{{"present", v.present}, {"gap_m", v.gap_m}, {"relative_speed_mps", v.relative_speed_mps}};
  };
  out["settings"] = {{"ego_speed_mps", g.base.ego_speed_mps},
                     {"base", {{"lead", veh(g.base.lead)}, {"lag", veh(g.base.lag)}, {"leader", veh(g.base.leader)}}},
                     {"gaps_m", g.gaps_m},
                     {"relative_speeds_mps", g.relative_speeds_mps},
                     {"sweeps", g.sweeps},
                     {"highway", "3 lanes x 3.75 m, ego lane 2 -> 3"},
                     {"planner", {{"max_start_delay_s", g.planner.max_start_delay_s}, {"max_duration_s", g.planner.max_duration_s},
                                  {"safety_buffer_m", g.planner.safety_buffer_m}}},
                     {"seed", nullptr}};
  nlohmann::json arr = nlohmann::json::array();
  int accepted = 0;
  for (const GapSweepCell& c : cells) {
    arr.push_back(CellJson(c));
    accepted += c.accepted ? 1 : 0;
  }
  out["cells"] = arr;
  out["accepted_count"] = accepted;
  out["wall_time_s"] = wall_s;
  WriteFileAtomically(o.json_path, [&](std::ostream& os) { os << out.dump(1) << '\n'; });
  if (!o.quiet) {
    for (const std::string& sweep : g.sweeps) {
      std::cout << "sweep " << sweep << ": accepted (A) / rejected (.) ; rows: relative speed m/s, columns: gap m\n      ";
      std::vector<double> gaps = g.gaps_m;
      std::sort(gaps.begin(), gaps.end());
      for (double gp : gaps) std::cout << std::setw(5) << gp;
      std::cout << "\n";
      for (double dv : g.relative_speeds_mps) {
        std::cout << std::setw(6) << dv;
        for (const GapSweepCell& c : cells)
          if (c.sweep == sweep && c.relative_speed_mps == dv) std::cout << std::setw(5) << (c.accepted ? "A" : ".");
        std::cout << "\n";
      }
    }
    std::cout << "wrote " << o.json_path << " (" << cells.size() << " cells, " << accepted << " accepted, " << std::fixed
              << std::setprecision(1) << wall_s << " s)\n";
  }
  if (o.plot) Plot("gap-sweep", o.json_path, OutDir(o.out_dir, o.json_path), o.quiet);
  return kExitOk;
}

}  // namespace

static const SubcommandRegistrar kAnalyzeLaneChanges("analyze lane-changes", [](CLI::App& app, Runner& run) {
  CLI::App* analyze = GetOrAddSubcommand(app, "analyze", "Planned lane changes against real drivers; gap sweeps");
  auto o = std::make_shared<LaneChangeOptions>();
  CLI::App* sub = analyze->add_subcommand(
      "lane-changes", "Detect the human lane changes of an NGSIM data set, re-plan and track each, compare");
  sub->add_option("--data", o->data, "NGSIM subset directory (with tracks/ or the CSVs) or official export CSV")->required();
  sub->add_option("--json", o->json_path, "Result JSON (written atomically)")->required()->check(kWritableFile);
  sub->add_option("--out", o->out_dir, "Folder for the figures (default: beside the JSON)")->check(kWritableDir);
  sub->add_option("--jobs", o->jobs, "Worker processes")->capture_default_str();
  sub->add_option("--max-tracks", o->max_tracks, "Only the first N tracks (0 = all)")->capture_default_str();
  sub->add_option("--examples", o->examples, "Changes that keep their sampled paths in the JSON")->capture_default_str();
  sub->add_option("--smoothing-window-s", o->smoothing_window_s, "Savitzky-Golay window length")->capture_default_str();
  sub->add_option("--smoothing-order", o->smoothing_order, "Savitzky-Golay polynomial degree")->capture_default_str();
  sub->add_option("--threshold-mps", o->threshold_mps, "Lateral speed that marks start and end")->capture_default_str();
  sub->add_flag("!--no-closed-loop", o->closed_loop, "Plan only, no MPC tracking");
  sub->add_flag("!--no-plot", o->plot, "Do not run scripts/plot_analysis.py");
  sub->add_flag("-q,--quiet", o->quiet, "No table");
  sub->callback([o, &run] { run = [o] { return RunLaneChanges(*o); }; });
});

static const SubcommandRegistrar kAnalyzeLcPlanner("analyze lc-planner", [](CLI::App& app, Runner& run) {
  CLI::App* analyze = GetOrAddSubcommand(app, "analyze", "Planned lane changes against real drivers; gap sweeps");
  auto o = std::make_shared<LcPlannerCliOptions>();
  CLI::App* sub = analyze->add_subcommand(
      "lc-planner", "The learned (LSTM) and the cubic lane-change planner against the drivers on a split of NGSIM lane changes");
  sub->add_option("--data", o->data, "NGSIM subset directory (with tracks/ or the CSVs) or official export CSV")->required();
  sub->add_option("--model", o->model, "lc-planner model file or name")->capture_default_str();
  sub->add_option("--json", o->json_path, "Result JSON (written atomically)")->required()->check(kWritableFile);
  sub->add_option("--split", o->split, "Which split of the lane changes")->check(CLI::IsMember({"train", "validation", "test", "all"}))->capture_default_str();
  sub->add_option("--examples", o->examples, "Records that keep their sampled profiles in the JSON")->capture_default_str();
  sub->add_flag("-q,--quiet", o->quiet, "No table");
  sub->footer(HelpFooter(
      "  safelane analyze lc-planner --data ../shared/data/ngsim-us101-subset/tracks --json results/lc-planner/test.json"));
  sub->callback([o, &run] { run = [o] { return RunLcPlannerCli(*o); }; });
});

static const SubcommandRegistrar kAnalyzeGapSweep("analyze gap-sweep", [](CLI::App& app, Runner& run) {
  CLI::App* analyze = GetOrAddSubcommand(app, "analyze", "Planned lane changes against real drivers; gap sweeps");
  auto o = std::make_shared<GapSweepCliOptions>();
  CLI::App* sub = analyze->add_subcommand("gap-sweep", "Lane-change planner over target-lane lead/lag and leader gaps x relative speeds");
  sub->add_option("--json", o->json_path, "Result JSON (written atomically)")->required()->check(kWritableFile);
  sub->add_option("--out", o->out_dir, "Folder for the heat maps (default: beside the JSON)")->check(kWritableDir);
  sub->add_option("--speed-mps", o->ego_speed_mps, "Ego speed")->capture_default_str();
  sub->add_option("--gaps", o->gaps_m, "Gaps to sweep, m (bumper to bumper)")->delimiter(',');
  sub->add_option("--relative-speeds", o->relative_speeds_mps, "Relative speeds to sweep, m/s (other - ego)")->delimiter(',');
  sub->add_option("--sweeps", o->sweeps, "Which sweeps: lead, lag, leader")->delimiter(',');
  sub->add_flag("!--no-plot", o->plot, "Do not run scripts/plot_analysis.py");
  sub->add_flag("-q,--quiet", o->quiet, "No table");
  sub->callback([o, &run] { run = [o] { return RunGapSweepCli(*o); }; });
});

}  // namespace safelane::cli
