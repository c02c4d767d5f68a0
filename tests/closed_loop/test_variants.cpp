// The registry of variants (safelane/experiment/variants.hpp): specs NAME and NAME=MODEL_FILE,
// predictors registered by code, the refusals, a model file run beside the built-in network of
// the same file (bit for bit the same episode, recorded with kind, path and SHA-256), a
// registered constant-acceleration predictor in a Monte-Carlo sweep, a journal of another model
// file refused, and the metric phase (MeasureEpisode) giving RunVariant's metrics.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "experiment/metrics_json.hpp"
#include "experiment/sweep.hpp"
#include "experiment/variant_json.hpp"
#include "safelane/core/checksum.hpp"
#include "safelane/core/error.hpp"
#include "safelane/experiment/comparison.hpp"
#include "safelane/experiment/monte_carlo.hpp"
#include "safelane/experiment/simulation.hpp"
#include "safelane/control/mpc.hpp"
#include "safelane/sim/mpc_controller.hpp"
#include "safelane/prediction/model.hpp"
#include "safelane/prediction/predictor.hpp"

using namespace safelane;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name)
      : path(fs::temp_directory_path() / ("safelane-variants-" + name + "-" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string operator/(const std::string& f) const { return (path / f).string(); }
};

std::string Slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The shipped LSTM of the default model set (ComparisonOptions::models = "sim"), copied under
// another name.
std::string CopyOfShippedLstm(const TempDir& dir, const std::string& name) {
  const std::string copy = dir / name;
  fs::copy_file(FindModelFile("lstm-sim"), copy, fs::copy_options::overwrite_existing);
  return copy;
}

// 3 s of the lane-change scenario (its lane request at 2 s; its brake event at 5 s left out):
// 30 MPC steps with forecasts.
Scenario Short() {
  Scenario s = BuiltinScenario("lane-change");
  s.duration_s = 3.0;
  s.events.clear();
  return s;
}

int Run(const std::string& cmd, const std::string& err) {
  const int status = std::system((cmd + " 2>" + err).c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A constant-acceleration predictor as a program would register it (the library's own CA model).
void RegisterConstantAcceleration(const std::string& name) {
  RegisterVariant(name, [](const ComparisonOptions&) -> MpcController::PredictorFactory {
    std::shared_ptr<const Predictor> p = MakePredictor("ca");
    return [p](const EgoObservation&) { return p; };
  });
}

}  // namespace

TEST_CASE("variant specs give their kind, model file and SHA-256", "[unit][variants]") {
  TempDir dir("parse");
  const ComparisonOptions o;
  const VariantSpec cv = ParseVariantSpec("cv", o);
  CHECK(cv.name == "cv");
  CHECK(cv.kind == VariantKind::kConstantVelocity);
  CHECK(cv.model_file.empty());
  CHECK(cv.model_sha256.empty());
  CHECK(ParseVariantSpec("oracle", o).kind == VariantKind::kOracle);

  const VariantSpec lstm = ParseVariantSpec("lstm", o);
  CHECK(lstm.kind == VariantKind::kNetwork);
  CHECK(lstm.predictor == "lstm-sim");
  CHECK(fs::path(lstm.model_file).filename() == "lstm-sim.json");
  CHECK(lstm.model_sha256 == Sha256Hex(Slurp(lstm.model_file)));
  CHECK(lstm.model_sha256.size() == 64);
  ComparisonOptions ngsim;
  ngsim.models = "ngsim";
  CHECK(ParseVariantSpec("nio", ngsim).predictor == "nio-ngsim");

  const std::string copy = CopyOfShippedLstm(dir, "copy.json");
  const VariantSpec mine = ParseVariantSpec("mine=" + copy, o);
  CHECK(mine.name == "mine");
  CHECK(mine.spec == "mine=" + copy);
  CHECK(mine.kind == VariantKind::kModelFile);
  CHECK(mine.model_file == copy);
  CHECK(mine.model_sha256 == lstm.model_sha256);  // the same bytes
  CHECK(mine.predictor == "lstm-sim");            // the name stored in the file

  const std::vector<VariantSpec> all = ParseVariantSpecs({"all", "mine=" + copy}, o);
  REQUIRE(all.size() == 5);
  CHECK(all[0].name == "lstm");
  CHECK(all[3].name == "oracle");
  CHECK(all[4].name == "mine");
  CHECK(ParseVariantSpecs({}, o).size() == 4);
  CHECK(SplitVariantList("cv,lstm,mine=a.json") == std::vector<std::string>{"cv", "lstm", "mine=a.json"});

  const json j = VariantSpecJson(mine);
  CHECK(j.at("kind") == "model-file");
  CHECK(j.at("model_file") == copy);
  CHECK(j.at("model_sha256") == lstm.model_sha256);
  CHECK(VariantSpecJson(cv).at("model_file").is_null());
}

TEST_CASE("bad variant specs are refused naming the spec or the file", "[unit][variants]") {
  TempDir dir("refusals");
  const ComparisonOptions o;
  CHECK_THROWS_AS(ParseVariantSpec("lstmx", o), InvalidParameter);
  CHECK_THROWS_WITH(ParseVariantSpec("lstmx", o), Catch::Contains("unknown variant \"lstmx\""));
  CHECK_THROWS_WITH(ParseVariantSpec("mine=", o), Catch::Contains("without a model file"));
  CHECK_THROWS_WITH(ParseVariantSpec("=x.json", o), Catch::Contains("invalid variant name"));
  CHECK_THROWS_WITH(ParseVariantSpec("a/b=x.json", o), Catch::Contains("invalid variant name"));
  CHECK_THROWS_WITH(ParseVariantSpec("all=x.json", o), Catch::Contains("invalid variant name"));
  const std::string missing = dir / "missing.json";
  CHECK_THROWS_AS(ParseVariantSpec("mine=" + missing, o), InputError);
  CHECK_THROWS_WITH(ParseVariantSpec("mine=" + missing, o), Catch::Contains(missing));

  // One weight changed: the checksum no longer matches.
  std::string text = Slurp(FindModelFile("lstm-sim"));
  const std::size_t at = text.find_first_of("123456789", text.find("\"values\":["));
  text[at] = text[at] == '9' ? '8' : static_cast<char>(text[at] + 1);
  const std::string corrupt = dir / "corrupt.json";
  { std::ofstream(corrupt, std::ios::binary) << text; }
  CHECK_THROWS_AS(ParseVariantSpec("bad=" + corrupt, o), InputError);
  CHECK_THROWS_WITH(ParseVariantSpec("bad=" + corrupt, o), Catch::Contains(corrupt) && Catch::Contains("checksum"));

  const std::string copy = CopyOfShippedLstm(dir, "copy.json");
  CHECK_THROWS_WITH(ParseVariantSpec("lstm=" + copy, o), Catch::Contains("is a registered variant"));
  CHECK_THROWS_WITH(ParseVariantSpecs({"cv", "cv"}, o), Catch::Contains("two variants named \"cv\""));
  CHECK_THROWS_WITH(ParseVariantSpecs({"a=" + copy, "a=" + copy}, o), Catch::Contains("two variants named \"a\""));
  CHECK_THROWS_WITH(ParseVariantSpecs({"all", "nio"}, o), Catch::Contains("two variants named \"nio\""));
  CHECK_THROWS_WITH(SplitVariantList("cv,,lstm"), Catch::Contains("empty item"));
  CHECK_THROWS_WITH(SplitVariantList("cv,"), Catch::Contains("empty item"));
}

TEST_CASE("variants registered by code join the registry once under a valid name", "[unit][variants]") {
  const std::vector<std::string> before = VariantNames();
  CHECK(std::vector<std::string>(before.begin(), before.begin() + 4) == BuiltinVariantNames());
  RegisterConstantAcceleration("ca-registry");
  const std::vector<std::string> after = VariantNames();
  REQUIRE(after.size() == before.size() + 1);
  CHECK(after.back() == "ca-registry");
  CHECK(ParseVariantSpec("ca-registry", ComparisonOptions{}).kind == VariantKind::kRegistered);
  CHECK_THROWS_WITH(RegisterConstantAcceleration("ca-registry"), Catch::Contains("already registered"));
  CHECK_THROWS_WITH(RegisterConstantAcceleration("cv"), Catch::Contains("already registered"));
  CHECK_THROWS_WITH(RegisterConstantAcceleration("bad name"), Catch::Contains("invalid variant name"));
  CHECK_THROWS_WITH(RegisterConstantAcceleration("all"), Catch::Contains("invalid variant name"));
  CHECK_THROWS_WITH(RegisterConstantAcceleration(""), Catch::Contains("invalid variant name"));
  CHECK_THROWS_WITH(RegisterVariant("no-factory", VariantFactory{}), Catch::Contains("without a factory"));
  CHECK(VariantNames().size() == after.size());
}

TEST_CASE("a model file as a variant drives the MPC exactly as the built-in variant of that file", "[integration][variants]") {
  TempDir dir("same-file");
  const std::string copy = CopyOfShippedLstm(dir, "my-lstm.json");
  const Scenario s = Short();
  const ComparisonOptions o;
  const VariantRun builtin = RunVariant(s, "lstm", o);
  const VariantRun mine = RunVariant(s, "mine=" + copy, o);
  CHECK(mine.variant == "mine");
  CHECK(mine.spec.kind == VariantKind::kModelFile);
  REQUIRE(builtin.steps.size() == mine.steps.size());
  REQUIRE(builtin.steps.size() >= 25);
  // Bit for bit: the forecasts (forecasts.csv) and plans (plan.csv) as written, and the states.
  WriteVariantOutputs(dir / "lstm", s, builtin, o);
  WriteVariantOutputs(dir / "mine", s, mine, o);
  CHECK(Slurp(dir / "lstm/forecasts.csv") == Slurp(dir / "mine/forecasts.csv"));
  CHECK(Slurp(dir / "lstm/plan.csv") == Slurp(dir / "mine/plan.csv"));
  CHECK(Slurp(dir / "lstm/agents.csv") == Slurp(dir / "mine/agents.csv"));
  CHECK(Slurp(dir / "lstm/forecasts.csv").size() > 1000);
  for (std::size_t k = 0; k < mine.steps.size(); ++k) {
    CHECK(mine.steps[k].ego.x_m == builtin.steps[k].ego.x_m);
    CHECK(mine.steps[k].ego.y_m == builtin.steps[k].ego.y_m);
    CHECK(mine.steps[k].command.accel_mps2 == builtin.steps[k].command.accel_mps2);
    CHECK(mine.steps[k].prediction_ade_m == builtin.steps[k].prediction_ade_m);
  }
  const json summary = json::parse(Slurp(dir / "mine/summary.json"));
  CHECK(summary.at("variant") == "mine");
  CHECK(summary.at("variant_spec").at("kind") == "model-file");
  CHECK(summary.at("variant_spec").at("model_file") == copy);
  CHECK(summary.at("variant_spec").at("model_sha256") == Sha256Hex(Slurp(copy)));
  const json builtin_summary = json::parse(Slurp(dir / "lstm/summary.json"));
  CHECK(builtin_summary.at("variant_spec").at("kind") == "network");
  CHECK(builtin_summary.at("variant_spec").at("model_sha256") == Sha256Hex(Slurp(copy)));
  // And a different network (the NIO) gives different forecasts: the comparison above can fail.
  const VariantRun other = RunVariant(s, "other=" + FindModelFile("nio-sim"), o);
  WriteVariantOutputs(dir / "other", s, other, o);
  CHECK(Slurp(dir / "other/forecasts.csv") != Slurp(dir / "lstm/forecasts.csv"));
}

TEST_CASE("simulate runs a model file beside the built-ins and records it", "[integration][variants][cli]") {
  TempDir dir("simulate");
  const std::string copy = CopyOfShippedLstm(dir, "copy.json");
  json scenario = json::parse(BuiltinScenarioText("lane-change"));
  scenario["duration_s"] = 2.0;
  scenario["events"] = json::array();  // its brake event is at 5 s
  { std::ofstream(dir / "short.json") << scenario.dump(2); }
  const std::string cli = std::string(SAFELANE_CLI) + " simulate --quiet --scenario " + (dir / "short.json");
  REQUIRE(Run(cli + " --variant lstm,mine=" + copy + " --out " + (dir / "out"), dir / "err") == 0);
  const std::string run = (fs::path(dir / "out") / scenario["name"].get<std::string>()).string();
  CHECK(Slurp(run + "/lstm/forecasts.csv") == Slurp(run + "/mine/forecasts.csv"));
  CHECK(Slurp(run + "/lstm/plan.csv") == Slurp(run + "/mine/plan.csv"));
  const json summary = json::parse(Slurp(dir / "out/summary.json"));
  const json& spec = summary.at("settings").at("variant_specs").at("mine");
  CHECK(spec.at("kind") == "model-file");
  CHECK(spec.at("model_file") == copy);
  CHECK(spec.at("model_sha256") == Sha256Hex(Slurp(copy)));
  CHECK(summary.at("scenarios").begin()->at("mine").at("variant_spec").at("spec") == "mine=" + copy);
  CHECK(summary.at("settings").at("variants") == json({"lstm", "mine"}));

  // Refusals, nothing written: a bad list is a bad command line (exit 2), a bad file bad input (3).
  const std::string refused = dir / "refused";
  struct Refusal {
    std::string spec, message;
    int exit_code;
  };
  const Refusal bad[] = {
      {"cv,nope", "unknown variant \"nope\"", 2},
      {"cv,mine=", "without a model file", 2},
      {"cv,cv", "two variants named \"cv\"", 2},
      {"cv,a=" + copy + ",a=" + copy, "two variants named \"a\"", 2},
      {"all,nio", "two variants named \"nio\"", 2},
      {"lstm=" + copy, "is a registered variant", 2},
      {"cv,mine=" + (dir / "missing.json"), dir / "missing.json", 3},
      {"cv,mine=" + (dir / "short.json"), "not a safelane prediction model", 3},
  };
  for (const Refusal& r : bad) {
    INFO(r.spec);
    CHECK(Run(cli + " --variant " + r.spec + " --out " + refused, dir / "err") == r.exit_code);
    const std::string err = Slurp(dir / "err");
    CHECK_THAT(err, Catch::Contains(r.message));
    if (r.exit_code == 2) CHECK_THAT(err, Catch::Contains("--variant"));
    CHECK_FALSE(fs::exists(refused));
    CHECK_FALSE(fs::exists(refused + ".partial"));
  }
  // The same through benchmark closed-loop: a missing file is refused before the journal is made.
  const std::string mc = dir / "mc.json";
  CHECK(Run(std::string(SAFELANE_CLI) + " benchmark closed-loop --quiet --episodes 1 --duration 2 --variant cv,mine=" +
                (dir / "missing.json") + " --json " + mc,
            dir / "err") == 3);
  CHECK_THAT(Slurp(dir / "err"), Catch::Contains(dir / "missing.json"));
  CHECK_FALSE(fs::exists(mc + ".partial.jsonl"));
  CHECK(Run(std::string(SAFELANE_CLI) + " benchmark closed-loop --quiet --episodes 1 --variant cv,cv --json " + mc,
            dir / "err") == 2);
  CHECK_THAT(Slurp(dir / "err"), Catch::Contains("two variants named \"cv\""));
}

TEST_CASE("RunSimulation runs what simulate runs and writes what it writes", "[integration][variants][cli]") {
  TempDir dir("run-simulation");
  // A family member of 2 s of the lane change (its brake event at 5 s left out), as a file for
  // the command line.
  Scenario base = BuiltinScenario("lane-change");
  base.duration_s = 2.0;
  base.events.clear();
  { std::ofstream(dir / "short.json") << ScenarioToJsonText(base); }
  SimulationOptions o;
  o.variants = {"cv", "ca-sim"};
  o.seed = 4;
  RegisterConstantAcceleration("ca-sim");
  const SimulationResult r = RunSimulation({base}, o);
  REQUIRE(r.runs.size() == 1);
  REQUIRE(r.runs[0].size() == 2);
  CHECK(ScenarioToJsonText(r.scenarios[0]) == ScenarioToJsonText(SampleScenario(base, 4)));
  CHECK(r.specs[1].kind == VariantKind::kRegistered);
  // The runs are RunVariant's on the sampled member, step for step.
  const VariantRun expected = RunVariant(SampleScenario(base, 4), "ca-sim");
  REQUIRE(r.runs[0][1].steps.size() == expected.steps.size());
  for (std::size_t k = 0; k < expected.steps.size(); ++k) {
    CHECK(r.runs[0][1].steps[k].ego.x_m == expected.steps[k].ego.x_m);
    CHECK(r.runs[0][1].steps[k].command.accel_mps2 == expected.steps[k].command.accel_mps2);
  }
  // No folder: nothing written.
  CHECK_FALSE(fs::exists(dir / "out"));
  const json summary = json::parse(r.summary_text);
  CHECK(summary.at("settings").at("variants") == json({"cv", "ca-sim"}));
  CHECK(summary.at("settings").at("member") == 4);

  // With a folder: the command's files; the summaries agree with the command's but for timing.
  o.variants = {"cv"};
  o.out_dir = dir / "lib";
  const SimulationResult written = RunSimulation({base}, o);
  REQUIRE(Run(std::string(SAFELANE_CLI) + " simulate --quiet --scenario " + (dir / "short.json") +
                  " --variant cv --seed 4 --out " + (dir / "cli"),
              dir / "err") == 0);
  const std::string name = written.scenarios[0].name;  // the member's name
  const std::string run = "/" + name + "/cv/";
  CHECK(Slurp(dir / ("lib" + run + "forecasts.csv")) == Slurp(dir / ("cli" + run + "forecasts.csv")));
  CHECK(Slurp(dir / ("lib" + run + "agents.csv")) == Slurp(dir / ("cli" + run + "agents.csv")));
  CHECK(Slurp(dir / "lib/summary.json") == written.summary_text);
  CHECK_FALSE(fs::exists(dir / "lib.partial"));
  json lib = json::parse(Slurp(dir / "lib/summary.json")), cli = json::parse(Slurp(dir / "cli/summary.json"));
  for (json* j : {&lib, &cli}) {
    (*j)["scenarios"][name]["cv"] = WithoutNonDeterministicKeys(j->at("scenarios").at(name).at("cv"));
    j->erase("provenance");
    j->at("scenario_definitions").at(name).erase("source");  // builtin: against the file's path
  }
  CHECK(lib == cli);

  // A folder that is not a simulate result is refused before anything runs.
  fs::create_directories(dir / "mine");
  { std::ofstream(dir / "mine/notes.txt") << "keep"; }
  o.out_dir = dir / "mine";
  CHECK_THROWS_MATCHES(RunSimulation({base}, o), InvalidParameter,
                       Catch::Predicate<InvalidParameter>([](const InvalidParameter& e) { return e.field() == "out_dir"; }));
  CHECK(fs::exists(dir / "mine/notes.txt"));
}

TEST_CASE("a predictor registered by code runs in a Monte-Carlo sweep in worker processes", "[integration][variants]") {
  TempDir dir("sweep");
  RegisterConstantAcceleration("ca");
  MonteCarloOptions o;
  o.scenario = "lane-change";
  o.episodes = 2;
  o.seed = 3;
  o.duration_s = 2.0;
  o.jobs = 2;  // forked workers inherit the registry
  o.variants = {"cv", "ca", "lstm"};
  o.result_path = dir / "mc.json";
  const MonteCarloOutcome out = RunMonteCarlo(o);
  REQUIRE(out.ok());
  REQUIRE(out.state == MonteCarloOutcome::State::kComplete);
  CHECK(out.variants == std::vector<std::string>{"cv", "ca", "lstm"});
  const json r = json::parse(Slurp(dir / "mc.json"));
  CHECK(r.at("variant_specs").at("ca").at("kind") == "registered");
  CHECK(r.at("variant_specs").at("cv").at("kind") == "constant-velocity");
  CHECK(r.at("variants").at("ca").at("episodes") == 2);
  CHECK(r.at("variant_specs").at("ca").at("model_file").is_null());
  // A built-in network's file by its name in the model search path (the same on every machine).
  CHECK(r.at("variant_specs").at("lstm").at("model_file") == "lstm-sim.json");
  CHECK(r.at("variant_specs").at("lstm").at("model_sha256") == Sha256Hex(Slurp(FindModelFile("lstm-sim"))));
  CHECK(r.at("sweep").at("variant_specs").size() == 3);
  // Each episode's record is the metrics of RunVariant on that family member.
  Scenario base = ResolveScenario("lane-change");
  base.duration_s = 2.0;  // as RunMonteCarlo shortens the family
  for (const json& rec : r.at("episode_records")) {
    const Scenario s = SampleScenario(base, rec.at("seed").get<std::uint64_t>());
    ComparisonOptions c;
    json expected = MetricsJson(RunVariant(s, "ca", c).metrics);
    expected["status"] = rec.at("variants").at("ca").at("status");
    CHECK(WithoutNonDeterministicKeys(rec.at("variants").at("ca")) == WithoutNonDeterministicKeys(expected));
    // CA differs from CV somewhere in the forecasts (accelerating traffic).
    CHECK(rec.at("variants").at("ca").at("prediction_ade_m") != rec.at("variants").at("cv").at("prediction_ade_m"));
  }
  const std::string csv = Slurp(dir / "mc.episodes.csv");
  CHECK_THAT(csv, Catch::Contains("\n0,3,ca,"));
  CHECK(out.episodes_csv == csv);  // the outcome carries the file's text
}

TEST_CASE("a sweep's workers run while the parent holds a controller", "[integration][variants]") {
  // A NonlinearMpc holds the process-wide Ipopt lock for its life (a Python safelane.Mpc kept
  // alive, a program's own controller): the workers forked meanwhile must not inherit the lock
  // held, or their first controller waits for it forever.
  const NonlinearMpc held(DynamicBicycle(VehicleParameters::Bmw320i(), MpcDynamicBicycleOptions()), ClosedLoopMpcSettings());
  MonteCarloOptions o;
  o.scenario = "lane-change";
  o.episodes = 2;
  o.duration_s = 2.5;  // past the lane request at 2 s
  o.jobs = 2;
  o.variants = {"cv"};
  const MonteCarloOutcome out = RunMonteCarlo(o);
  CHECK(out.ok());
  CHECK(out.new_episodes == 2);
}

TEST_CASE("a sweep's journal of another model file is not resumed", "[integration][variants]") {
  TempDir dir("journal");
  const std::string model = CopyOfShippedLstm(dir, "mine.json");
  MonteCarloOptions o;
  o.episodes = 2;
  o.duration_s = 2.0;
  o.variants = {"mine=" + model};
  o.result_path = dir / "mc.json";
  o.max_new_episodes = 1;
  REQUIRE(RunMonteCarlo(o).state == MonteCarloOutcome::State::kStopped);
  const json header = json::parse(Slurp(dir / "mc.json.partial.jsonl").substr(0, Slurp(dir / "mc.json.partial.jsonl").find('\n')));
  CHECK(header.at("sweep").at("variant_specs").at(0).at("model_sha256") == Sha256Hex(Slurp(model)));
  // The same path, another network: the journal belongs to another sweep.
  fs::copy_file(FindModelFile("nio-sim"), model, fs::copy_options::overwrite_existing);
  o.resume = true;
  CHECK_THROWS_WITH(RunMonteCarlo(o), Catch::Contains("belongs to another sweep") && Catch::Contains("variant_specs"));
  // The original file again: it resumes and completes.
  fs::copy_file(FindModelFile("lstm-sim"), model, fs::copy_options::overwrite_existing);
  o.max_new_episodes = 0;
  const MonteCarloOutcome done = RunMonteCarlo(o);
  CHECK(done.state == MonteCarloOutcome::State::kComplete);
  CHECK(done.resumed == 1);
}

TEST_CASE("an episode measured through the public functions has RunVariant's metrics", "[integration][variants]") {
  const Scenario s = Short();
  const ComparisonOptions o;
  const VariantRun reference = RunVariant(s, "lstm", o);
  // A program's own loop: the variant's predictor, the MPC, the recorded episode, the metrics.
  const VariantSpec spec = ParseVariantSpec("lstm", o);
  MpcController controller(MakeVariantPredictorFactory(spec, o), spec.predictor, o.controller);
  EpisodeOptions eo = o.episode;
  eo.record = true;
  const EpisodeResult episode = RunEpisode(s, controller, eo);
  const MeasuredEpisode measured = MeasureEpisode(s, episode, controller.log(), controller.aborts(), o);
  CHECK(WithoutNonDeterministicKeys(MetricsJson(measured.metrics)) == WithoutNonDeterministicKeys(MetricsJson(reference.metrics)));
  REQUIRE(measured.steps.size() == reference.steps.size());
  for (std::size_t k = 0; k < measured.steps.size(); ++k) {
    CHECK(measured.steps[k].rai_gap_actual == reference.steps[k].rai_gap_actual);
    CHECK(measured.steps[k].prediction_ade_m == reference.steps[k].prediction_ade_m);
  }
  CHECK(std::isfinite(measured.metrics.prediction_ade_m));
  CHECK(measured.metrics.distance_m > 10.0);
}
