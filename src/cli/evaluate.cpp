// `safelane evaluate`: RMSE at 1..5 s, ADE, FDE (and lane-change intention metrics for the
// intention model) of a predictor ("cv", "ca", a shipped model name or a model file) on a
// split of an NGSIM data set; prints a table and writes JSON with provenance, and with
// --forecasts every window's features, truth and forecast (docs/prediction.md, "Window forecasts").
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "experiment/evaluation_shards.hpp"
#include "experiment/shards.hpp"
#include "safelane/core/error.hpp"
#include "safelane/core/io.hpp"
#include "safelane/core/version.hpp"
#include "safelane/prediction/dataset.hpp"
#include "safelane/prediction/evaluation.hpp"
#include "safelane/prediction/predictors.hpp"

namespace safelane::cli {
namespace {

struct EvaluateOptions {
  std::string data, model, split = "test", json, shard, forecasts;
  bool quiet = false;
  std::string subset = "all";
  ProtocolOptions protocol;  ///< --config's protocol section (for cv and ca; a network uses its own)
  std::shared_ptr<ConfigState> config;
};

int SplitIndex(const std::string& s) {
  if (s == "train") return 0;
  if (s == "validation") return 1;
  if (s == "test") return 2;
  if (s == "all") return -1;
  throw InvalidParameter("--split", "unknown split '" + s + "'");
}

int RunEvaluate(const EvaluateOptions& o) {
  if (o.config) o.config->Check();
  const int split = SplitIndex(o.split);
  const std::unique_ptr<Predictor> predictor = MakePredictor(o.model);
  ProtocolOptions protocol = o.protocol;
  if (auto* net = dynamic_cast<const NetworkPredictor*>(predictor.get())) protocol = net->model().protocol;
  const Dataset data = LoadDataset(o.data, protocol);
  EvaluationOptions eo;
  const ShardSpec shard = o.shard.empty() ? ShardSpec{} : ShardSpec::Parse(o.shard);
  if (!shard.whole() && o.json.empty()) throw InvalidParameter("--shard", "needs --json FILE (the shard's partial result)");
  eo.shard_index = shard.index;
  eo.shard_count = shard.count;
  eo.interacting_only = o.subset == "interacting";
  std::string forecasts;  // the --forecasts CSV, written after the evaluation succeeded
  if (!o.forecasts.empty()) {
    forecasts = WindowForecastCsvHeader(data.options.history_steps, data.options.future_steps);
    eo.on_window = [&forecasts](const WindowForecast& f) { AppendWindowForecastCsv(f, forecasts); };
  }
  const EvaluationResult r = Evaluate(*predictor, data, split, eo);
  if (!o.forecasts.empty()) {
    WriteFileAtomically(o.forecasts, [&](std::ostream& os) { os << forecasts; });
    if (!o.quiet) std::cout << "wrote " << o.forecasts << " (" << r.samples << " windows)\n";
  }
  if (!o.quiet) std::cout << (shard.whole() ? "" : "shard " + shard.ToString() + " (partial): ") << FormatEvaluationTable(r);
  if (!o.json.empty()) {
    // What makes two shards one evaluation. The effective protocol (a network's own, else the
    // configuration's) is in config: rerun with `safelane evaluate --config <this file> ...`.
    const nlohmann::json identity = {{"model", r.model},
                                     {"model_source", o.model},
                                     {"data", o.data},
                                     {"tracks", data.tracks.size()},
                                     {"settings", o.subset == "all" ? nlohmann::json{{"split", o.split}}
                                                                    : nlohmann::json{{"split", o.split}, {"subset", o.subset}}},
                                     {"horizons_s", eo.horizons_s},
                                     {"sample_period_s", data.options.sample_period_s()},
                                     {"config", {{"protocol", ConfigToJson(protocol)}}},
                                     {"commit", GetBuildInfo().commit}};
    nlohmann::json j;
    if (shard.whole()) {
      j = EvaluationResultJson(r, identity);
    } else {
      j = {{"format", kEvaluationShardFormat}, {"shard", shard.ToString()}, {"identity", identity},
           {"sums", EvaluationSumsToJson(r.sums)}, {"wall_time_s", r.seconds}, {"provenance", ProvenanceJson()}};
    }
    WriteFileAtomically(o.json, [&](std::ostream& os) { os << j.dump(2) << '\n'; });
    if (!o.quiet) std::cout << "wrote " << o.json << "\n";
  }
  return kExitOk;
}

}  // namespace

static const SubcommandRegistrar kEvaluate("evaluate", [](CLI::App& app, Runner& run) {
  auto opts = std::make_shared<EvaluateOptions>();
  CLI::App* sub = app.add_subcommand("evaluate", "Evaluate a motion predictor on an NGSIM split (RMSE, ADE, FDE, intention)");
  opts->config = AddConfigOption(
      sub, [opts](const ConfigFile& f) { LoadConfigSection(f, "protocol", opts->protocol); }, "protocol");
  sub->add_option("--data", opts->data, "NGSIM data: a folder of the metric subset (its CSVs, or its root with tracks/) or an official export CSV")->required();
  sub->add_option("--model", opts->model, "cv, ca, a shipped model (lstm-ngsim, nio-ngsim, intention-ngsim) or a model file")->required();
  sub->add_option("--split", opts->split, "Split to evaluate")->check(CLI::IsMember({"test", "all", "train", "validation"}))->capture_default_str();
  sub->add_option("--subset", opts->subset,
                  "Trajectory windows: all, or interacting (another vehicle changes into the target's lane ahead of it "
                  "within the horizon; docs/prediction.md)")
      ->check(CLI::IsMember({"all", "interacting"}))
      ->capture_default_str();
  sub->add_option("--json", opts->json, "Write the metrics as JSON to this file")->check(kWritableFile);
  sub->add_option("--shard", opts->shard,
                  "Evaluate shard I of N (tracks with vehicle id mod N == I); --json gets its partial sums for 'safelane merge'");
  sub->add_option("--forecasts", opts->forecasts,
                  "Write every evaluated window as a CSV row: its network input features, present state, true and "
                  "predicted future (docs/prediction.md, \"Window forecasts\")")
      ->check(kWritableFile);
  AddVerbosityFlags(sub, opts->quiet);
  sub->footer(HelpFooter(
      "  safelane evaluate --data ../shared/data/ngsim-us101-subset/tracks --model lstm-ngsim --json lstm.json\n"
      "  safelane evaluate --data tracks/ --model lstm-ngsim --forecasts windows.csv\n"
      "  safelane evaluate --data trajectories-0750am-0805am.csv --model cv --split all\n"
      "  safelane evaluate --data tracks/ --model my-lstm.json --json my.json\n"
      "  for i in 0 1 2; do safelane evaluate --data tracks/ --model lstm-ngsim --shard $i/3 --json e$i.json; done\n"
      "  safelane merge e.json e0.json e1.json e2.json"));
  sub->callback([opts, &run] { run = [opts] { return RunEvaluate(*opts); }; });
});

}  // namespace safelane::cli
