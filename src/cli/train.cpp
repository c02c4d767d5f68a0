// `safelane train`: trains a network predictor (lstm, nio or intention) on an NGSIM data set
// with the standard protocol, shows progress (epoch, batch, loss, validation metrics, time
// left), writes a checkpoint atomically after every epoch (--resume continues from it), and
// writes the model file with its training record and its metrics on the validation and test
// splits. `--model lc-planner` trains the learned lane-change planner instead
// (planning/lstm_lane_change_planner.hpp) on the lane changes the analysis detects
// (analysis/lane_change_training_data.hpp), split as the predictors' protocol.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "safelane/analysis/lane_change_training_data.hpp"
#include "safelane/core/error.hpp"
#include "safelane/planning/lstm_lane_change_planner.hpp"
#include "safelane/prediction/dataset.hpp"
#include "safelane/prediction/evaluation.hpp"
#include "safelane/prediction/predictors.hpp"
#include "safelane/prediction/training.hpp"

namespace safelane::cli {
namespace {

using json = nlohmann::json;

struct TrainCliOptions {
  std::string data, kind = "lstm", out, name, checkpoint;
  std::uint64_t seed = 1;
  double intention_horizon_s = ProtocolOptions{}.intention_horizon_s;
  TrainOptions train;
  ProtocolOptions protocol;  ///< --config's protocol section; --intention-horizon overrides
  bool resume = false, quiet = false, no_test = false;
  LstmPlannerTrainOptions planner;  ///< --model lc-planner
  std::string safety_timing = ToString(LaneChangeSafetyPenalty{}.timing);
  std::string neighbour_pooling;  ///< --neighbour-pooling; empty: the configuration's (default concat)
  /// Options given on the command line (lc-planner: the others keep the planner's defaults).
  bool epochs_given = false, patience_given = false, batch_given = false, lr_given = false, clip_given = false;
  std::string command;
  std::shared_ptr<ConfigState> config;
};

std::string Clock(double s) {
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02ld:%02ld", t / 60, t % 60);
  return buf;
}

json LossJson(const PlannerLoss& l) { return {{"imitation", l.imitation}, {"safety", l.safety}, {"total", l.total}}; }

int RunTrainLaneChangePlanner(const TrainCliOptions& o) {
  LstmPlannerTrainOptions t = o.planner;
  t.safety.timing = ParseSafetyPenaltyTiming(o.safety_timing, "--safety-timing");
  t.seed = o.seed;
  if (o.epochs_given) t.max_epochs = o.train.max_epochs;
  if (o.patience_given) t.patience = o.train.patience;
  if (o.batch_given) t.batch_size = o.train.batch_size;
  if (o.lr_given) t.adam.learning_rate = o.train.adam.learning_rate;
  if (o.clip_given) t.clip_norm = o.train.clip_norm;
  LaneChangeTrainingDataOptions data_options;
  data_options.protocol = o.protocol;
  data_options.window_steps = t.architecture.window_steps;
  data_options.profile_points = t.architecture.profile_points;
  std::error_code ec;
  const std::vector<NgsimTrack> tracks =
      std::filesystem::is_regular_file(o.data, ec) ? ReadOfficialTracks(o.data) : ReadSubsetDirectory(o.data);
  const LaneChangeTrainingData data = BuildLaneChangeTrainingData(tracks, data_options);
  std::vector<const LaneChangeExample*> split[3];
  for (const LaneChangeExample& e : data.examples) split[e.split].push_back(&e);
  if (!o.quiet)
    std::cerr << "train lc-planner: " << tracks.size() << " tracks, " << data.changes << " lane changes, " << data.examples.size()
              << " with a full window (train " << split[0].size() << ", validation " << split[1].size() << ", test "
              << split[2].size() << ") from " << o.data << "\n";
  const auto progress = [&](const LstmPlannerProgress& p) {
    if (o.quiet) return;
    char buf[256];
    std::snprintf(buf, sizeof buf, "epoch %d/%d  train %.4f (imitation %.4f, safety %.3f)  validation %.4f%s", p.epoch,
                  t.max_epochs, p.train.total, p.train.imitation, p.train.safety, p.validation.total, p.improved ? "  *best" : "");
    std::cerr << buf << "\n";
  };
  LstmLaneChangePlannerModel model = TrainLstmLaneChangePlanner(split[0], split[1], t, progress);
  model.name = o.name.empty() ? std::filesystem::path(o.out).stem().string() : o.name;
  json training = json::parse(model.training_json);
  training["command"] = o.command;
  training["data"] = {{"source", o.data},
                      {"tracks", tracks.size()},
                      {"lane_changes", data.changes},
                      {"dropped_short_history", data.dropped_short_history},
                      {"examples", {{"train", split[0].size()}, {"validation", split[1].size()}, {"test", split[2].size()}}}};
  model.training_json = training.dump();
  json metrics = json::parse(model.metrics_json);
  // The drivers' own plans under the penalty (what the imitation targets cost), per split.
  for (int s = 0; s < 3; ++s) {
    if (split[s].empty()) continue;
    const char* name = s == 0 ? "train" : (s == 1 ? "validation" : "test");
    if (s == 2 && !o.no_test) metrics["test"] = LossJson(EvaluatePlannerLoss(model, split[2]));
    const PlannerBatch<double> b = MakePlannerBatch<double>(split[s], model.normalisation, model.architecture);
    metrics["drivers_safety"][name] = SafetyPenalty<double>(b.target, split[s], model.normalisation, model.safety, nullptr);
  }
  model.metrics_json = metrics.dump();
  SaveLstmLaneChangePlanner(model, o.out);
  if (!o.quiet) {
    std::cout << "lc-planner losses (imitation, safety penalty; drivers' own plans' penalty):\n";
    for (const char* name : {"train", "validation", "test"})
      if (metrics.contains(name))
        std::cout << "  " << name << ": imitation " << metrics[name]["imitation"].get<double>() << ", safety "
                  << metrics[name]["safety"].get<double>() << "; drivers " << metrics["drivers_safety"].value(name, 0.0) << "\n";
    std::cout << "wrote " << o.out << "\n";
  }
  return kExitOk;
}

int RunTrain(TrainCliOptions o) {
  if (o.kind == "lc-planner") return RunTrainLaneChangePlanner(o);
  if (o.config) o.config->Check();
  TrainOptions t = o.train;
  t.kind = ModelKindFromString(o.kind);
  for (const auto& [name, value] : NeighbourPoolingNames())
    if (o.neighbour_pooling == name) t.architecture.neighbour_pooling = value;
  t.seed = o.seed;
  t.resume = o.resume;
  t.checkpoint_path = o.checkpoint.empty() ? o.out + ".checkpoint" : o.checkpoint;
  if (o.resume && !std::filesystem::exists(t.checkpoint_path))
    throw InputError(t.checkpoint_path, 0, "no checkpoint to resume from");
  ProtocolOptions protocol = o.protocol;
  protocol.intention_horizon_s = o.intention_horizon_s;
  const Dataset data = LoadDataset(o.data, protocol);
  if (!o.quiet)
    std::cerr << "train " << o.kind << ": " << data.tracks.size() << " tracks, " << data.windows.size()
              << " windows from " << o.data << "\n";
  const bool tty = ShowProgress(o.quiet);
  const ProgressCallback progress = [&](const TrainProgress& p) {
    if (o.quiet) return;
    char buf[320];
    if (p.epoch_done) {
      std::snprintf(buf, sizeof buf, "epoch %d/%d  loss %.4f  val rmse %.3f m  val rmse@5s %.3f m%s  %s elapsed, <= %s left%s",
                    p.epoch, p.max_epochs, p.train_loss, p.val_rmse_m, p.val_rmse_5s_m,
                    t.kind == ModelKind::kIntention ? ("  val acc " + std::to_string(p.val_accuracy).substr(0, 5)).c_str() : "",
                    Clock(p.elapsed_s).c_str(), Clock(p.remaining_s).c_str(), p.improved ? "  *best" : "");
      std::cerr << (tty ? "\r\033[K" : "") << buf << "\n";
    } else if (tty) {
      std::snprintf(buf, sizeof buf, "epoch %d/%d  batch %ld/%ld  loss %.4f  %s elapsed, <= %s left", p.epoch, p.max_epochs,
                    p.batch, p.batches, p.train_loss, Clock(p.elapsed_s).c_str(), Clock(p.remaining_s).c_str());
      std::cerr << "\r\033[K" << buf << std::flush;
    }
  };
  PredictionModel model = TrainModel(data, t, progress);
  model.name = o.name.empty() ? std::filesystem::path(o.out).stem().string() : o.name;
  nlohmann::json training = nlohmann::json::parse(model.training_json);
  training["command"] = o.command;
  // The effective configuration: `safelane train --config <model file> --data ... --out ...`
  // trains with the same settings.
  training["config"] = {{"train", ConfigToJson(t)}, {"protocol", ConfigToJson(protocol)}};
  model.training_json = training.dump();
  nlohmann::json metrics = nlohmann::json::parse(model.metrics_json);
  if (!o.no_test) {
    const NetworkPredictor predictor(model);
    const EvaluationResult r = Evaluate(predictor, data, static_cast<int>(Split::kTest));
    metrics["test"] = nlohmann::json::parse(EvaluationToJsonText(r));
    if (!o.quiet) std::cout << FormatEvaluationTable(r);  // results on stdout (docs/cli.md), progress on stderr
  }
  model.metrics_json = metrics.dump();
  SaveModel(model, o.out);
  if (!o.quiet) std::cout << "wrote " << o.out << "\n";
  return kExitOk;
}

}  // namespace

static const SubcommandRegistrar kTrain("train", [](CLI::App& app, Runner& run) {
  auto o = std::make_shared<TrainCliOptions>();
  CLI::App* sub = app.add_subcommand("train", "Train a network: a motion predictor (lstm, nio, intention, social) or the lane-change planner (lc-planner), on NGSIM-format tracks");
  o->config = AddConfigOption(
      sub,
      [o](const ConfigFile& f) {
        if (LoadConfigSection(f, "train", o->train)) {
          o->kind = ToString(o->train.kind);
          o->seed = o->train.seed;
        }
        if (LoadConfigSection(f, "protocol", o->protocol)) o->intention_horizon_s = o->protocol.intention_horizon_s;
      },
      "train, protocol");
  sub->add_option("--data", o->data, "NGSIM data: a folder of the metric subset (its CSVs, or its root with tracks/) or an official export CSV")->required();
  sub->add_option("--model", o->kind, "Network to train")->check(CLI::IsMember({"lstm", "nio", "intention", "social", "lc-planner"}))->capture_default_str();
  sub->add_option("--out", o->out, "Model file to write")->required()->check(kWritableFile);
  sub->add_option("--name", o->name, "Model name stored in the file (default: the file's stem)");
  sub->add_option("--seed", o->seed, "Seed of the initialisation and the batch order")->capture_default_str();
  sub->add_option("--checkpoint", o->checkpoint, "Checkpoint file (default: OUT.checkpoint)")->check(kWritableFile);
  sub->add_flag("--resume", o->resume, "Continue from the checkpoint");
  sub->add_option("--epochs", o->train.max_epochs, "Maximum epochs")->capture_default_str();
  sub->add_option("--patience", o->train.patience, "Early stopping: epochs without improvement")->capture_default_str();
  sub->add_option("--batch", o->train.batch_size, "Mini-batch size")->capture_default_str();
  sub->add_option("--lr", o->train.adam.learning_rate, "Adam learning rate")->capture_default_str();
  sub->add_option("--lr-decay", o->train.learning_rate_decay, "Learning-rate factor per epoch")->capture_default_str();
  sub->add_option("--clip", o->train.clip_norm, "Gradient-norm clip (0 = off)")->capture_default_str();
  sub->add_option("--train-stride", o->train.train_stride, "Use every n-th training window")->capture_default_str();
  sub->add_option("--max-minutes", o->train.max_minutes, "Stop after the epoch that passes this wall time (0 = no limit)")->capture_default_str();
  sub->add_option("--encoder-hidden", o->train.architecture.encoder_hidden, "LSTM encoder units")->capture_default_str();
  sub->add_option("--decoder-hidden", o->train.architecture.decoder_hidden, "LSTM decoder units")->capture_default_str();
  sub->add_option("--classifier-hidden", o->train.architecture.classifier_hidden, "Intention LSTM units")->capture_default_str();
  sub->add_option("--nio-delays", o->train.architecture.nio_delays, "NIO tapped delay line length")->capture_default_str();
  sub->add_option("--nio-hidden", o->train.architecture.nio_hidden, "NIO hidden tanh units")->capture_default_str();
  sub->add_option("--class-weight-power", o->train.class_weight_power, "Intention class weights (N/(3 N_c))^p")->capture_default_str();
  sub->add_option("--interacting-weight", o->train.interacting_weight,
                  "Loss weight of the training windows in which a neighbour cuts in ahead (evaluate --subset interacting), the others' 1")
      ->capture_default_str();
  sub->add_option("--neighbour-pooling", o->neighbour_pooling, "social: the slots kept apart (concat) or their masked mean")
      ->check(CLI::IsMember({"concat", "mean"}));
  sub->add_flag("--mirror", o->train.mirror_augmentation, "Also train on the mirror image (y -> -y, left <-> right) of every training window");
  sub->add_option("--intention-horizon", o->intention_horizon_s, "Label left/right when the crossing is at most this far ahead [s]")->capture_default_str();
  sub->add_option("--planner-hidden", o->planner.architecture.hidden, "lc-planner: LSTM units")->capture_default_str();
  sub->add_option("--safety-weight", o->planner.safety.weight, "lc-planner: weight lambda of the safety penalty")->capture_default_str();
  sub->add_option("--safety-timing", o->safety_timing,
                  "lc-planner: lateral timing of the safety penalty: the driver's (it acts on the longitudinal plan alone) "
                  "or the plan's own")
      ->check(CLI::IsMember({"driver", "planned"}))
      ->capture_default_str();
  sub->add_flag("--no-test", o->no_test, "Do not evaluate on the test split after training");
  AddVerbosityFlags(sub, o->quiet);
  sub->footer(HelpFooter(
      "  safelane train --data ../shared/data/ngsim-us101-subset/tracks --model lstm --out models/lstm-ngsim.json --seed 1\n"
      "  safelane train --data trajectories-0750am-0805am.csv --model nio --out my-nio.json --epochs 5\n"
      "  safelane train --data ../shared/data/ngsim-us101-subset/tracks --model lc-planner --out models/lc-planner-ngsim.json\n"
      "  safelane train --config my.json --data tracks/ --out my-lstm.json      # train and protocol sections\n"
      "  safelane train --config my-lstm.json --data tracks/ --out again.json  # the settings a model file records\n"
      "Progress (epoch, batch, loss, time left) goes to stderr when it is a terminal; per-epoch lines otherwise."));
  sub->callback([o, sub, &run] {
    std::string cmd = "safelane train";
    for (const auto& opt : sub->get_options())
      if (opt->count() && opt->get_name() != "--help") {
        cmd += " " + opt->get_name();
        for (const auto& v : opt->results()) cmd += " " + v;
      }
    o->command = cmd;
    o->epochs_given = sub->get_option("--epochs")->count() > 0;
    o->patience_given = sub->get_option("--patience")->count() > 0;
    o->batch_given = sub->get_option("--batch")->count() > 0;
    o->lr_given = sub->get_option("--lr")->count() > 0;
    o->clip_given = sub->get_option("--clip")->count() > 0;
    run = [o] { return RunTrain(*o); };
  });
});

}  // namespace safelane::cli
