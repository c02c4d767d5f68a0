// `safelane generate-dataset`: randomised multi-lane IDM/MOBIL traffic written as thousands of
// vehicle tracks in the per-vehicle format of the NGSIM US-101 metric subset, for training the
// simulation predictors (lstm-sim, nio-sim, intention-sim). See docs/simulation.md.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "safelane/experiment/traffic_dataset.hpp"

namespace safelane::cli {

namespace {
struct GenerateOptions {
  std::string out_dir;
  DatasetOptions data;
  std::vector<double> density{10.0, 45.0};
  std::vector<double> truck_fraction{0.0, 0.15};
  bool quiet = false;
};

int RunGenerate(GenerateOptions o) {
  o.data.density_veh_per_km_lane = {o.density.at(0), o.density.at(1)};
  o.data.truck_fraction = {o.truck_fraction.at(0), o.truck_fraction.at(1)};
  const bool tty = ShowProgress(o.quiet);
  const auto start = std::chrono::steady_clock::now();
  const DatasetStats st = GenerateDataset(o.out_dir, o.data, [&](int done, int total) {
    if (!tty) return;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::fprintf(stderr, "\r\033[Kepisode %d/%d  %.0f s elapsed, ~%.0f s left", done, total, elapsed,
                 elapsed / done * (total - done));
    if (done == total) std::fputc('\n', stderr);
  });
  if (!o.quiet) {
    std::cout << "generate-dataset: " << st.episodes << " episodes, " << st.tracks << " tracks, " << st.rows
              << " rows, " << st.lane_changes << " lane changes, " << st.collisions << " contacts\n"
              << "  traffic model: " << st.vehicle_steps << " vehicle steps, " << st.simulated_s
              << " s simulated in " << st.traffic_wall_s << " s wall; total " << st.wall_s << " s with writing\n"
              << "  wrote " << o.out_dir << "/tracks/*.csv, README.md, manifest.json\n";
  }
  return kExitOk;
}
}  // namespace

static const SubcommandRegistrar kGenerateDataset("generate-dataset", [](CLI::App& app, Runner& run) {
  auto o = std::make_shared<GenerateOptions>();
  CLI::App* sub = app.add_subcommand("generate-dataset",
                                     "Simulated IDM/MOBIL highway traffic as NGSIM-subset-format vehicle tracks");
  sub->add_option("--out", o->out_dir, "Output folder (tracks/, README.md, manifest.json)")->required()->check(kWritableDir);
  sub->add_option("--seed", o->data.seed, "Random seed")->capture_default_str();
  sub->add_option("--episodes", o->data.episodes, "Independent traffic episodes")->capture_default_str();
  sub->add_option("--duration", o->data.duration_s, "Recorded seconds per episode")->capture_default_str();
  sub->add_option("--warmup", o->data.warmup_s, "Unrecorded seconds before recording")->capture_default_str();
  sub->add_option("--lanes", o->data.lane_count, "Number of lanes")->capture_default_str();
  sub->add_option("--lane-width", o->data.lane_width_m, "Lane width [m]")->capture_default_str();
  sub->add_option("--road-length", o->data.road_length_m, "Initial placement stretch [m]")->capture_default_str();
  sub->add_option("--density", o->density, "Range of densities [veh/km/lane]: MIN MAX")->expected(2)->capture_default_str();
  sub->add_option("--truck-fraction", o->truck_fraction, "Range of truck shares: MIN MAX")->expected(2)->capture_default_str();
  sub->add_option("--braking-events", o->data.braking_events_per_episode, "Random braking events per episode")
      ->capture_default_str();
  AddVerbosityFlags(sub, o->quiet);
  sub->footer(HelpFooter(
      "  safelane generate-dataset --out data/sim --seed 1 --episodes 20      # the data set of lstm-sim, nio-sim\n"
      "  safelane generate-dataset --out data/small --episodes 2 --duration 60  # a quick one for trying train\n"
      "The settings and the seed are recorded in <out>/manifest.json and <out>/README.md."));
  sub->callback([o, &run] { run = [o] { return RunGenerate(*o); }; });
});

}  // namespace safelane::cli
