// Bad input at every entry point of the safelane program (docs/reliability.md): each case
// writes its input files into a fresh temporary folder, runs the real binary there, and checks
// the exit code (2: bad command line, 3: bad input file or value), that the message names the
// file / line / field and what was expected, and that no output file or folder appeared.
#include <catch2/catch.hpp>
#include <cstdio>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "reliability/cli_runner.hpp"
#include "safelane/core/checksum.hpp"

namespace {

using safelane::test::RunCli;
using safelane::test::TempDir;
using safelane::test::WriteText;

// A small valid scenario (2 s, one agent, a family); the cases below break one thing in it.
const std::string kScenario = R"({
  "name": "tiny",
  "duration_s": 2.0,
  "time_step_s": 0.1,
  "road": {"lane_count": 3, "lane_width_m": 3.75},
  "ego": {"lane": 2, "speed_mps": 25.0, "target_lane": 2},
  "agents": [{"id": 1, "type": "car", "lane": 2, "dx_m": 40.0, "speed_mps": 25.0}],
  "events": [{"type": "brake", "agent": 1, "time_s": 1.0, "decel_mps2": 3.0, "duration_s": 1.0}],
  "family": {"gap_offset_m": [-2.0, 2.0]}
})";

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  if (pos == std::string::npos) throw std::logic_error("test setup: '" + from + "' not in the text");
  return s.replace(pos, from.size(), to);
}

const std::string kSubsetHeader =
    "Vehicle_ID,Frame_ID,Total_Frames,Global_Time,local_x(m),local_y(m),v_Vel(m),v_Acc(m),H_v_Vel(m),H_v_Acc(m),"
    "Space_Headway(m),Time_Headway\n";
std::string SubsetRow(int frame, const std::string& x = "5.5", const std::string& y = "") {
  return "1002," + std::to_string(frame) + ",100,0," + x + "," + (y.empty() ? std::to_string(10.0 + frame) : y) +
         ",11.5,0.0,,,14.9,1.3\n";
}
std::string SubsetTrack(int rows) {
  std::string t = kSubsetHeader;
  for (int i = 0; i < rows; ++i) t += SubsetRow(100 + i);
  return t;
}
// `vehicles` tracks of `rows` frames each in one file: enough windows for every split.
std::string SubsetTracks(int vehicles, int rows) {
  std::string t = kSubsetHeader;
  for (int v = 0; v < vehicles; ++v)
    for (int i = 0; i < rows; ++i)
      t += std::to_string(2000 + v) + "," + std::to_string(100 + i) + ",100,0,5.5," + std::to_string(10.0 + 1.15 * i) +
           ",11.5,0.0,,,14.9,1.3\n";
  return t;
}

// The shipped nio-sim model with its content changed by `change` and the checksum made to match
// again: the loader's checks behind the checksum see the change.
std::string ModelWith(const std::function<void(nlohmann::json&)>& change) {
  nlohmann::json file = nlohmann::json::parse(safelane::test::ReadAll(std::string(SAFELANE_TEST_SOURCE_DIR) + "/models/nio-sim.json"));
  nlohmann::json& content = file["content"];
  change(content);
  file["checksum_fnv1a64"] = safelane::Fnv1a64Hex(content.dump(), safelane::kModelFileFnvOffsetBasis);  // docs/prediction.md
  return file.dump();
}

struct Case {
  std::string name;
  std::map<std::string, std::string> files;  ///< relative path -> content ("<dir>" makes an empty folder)
  std::vector<std::string> args;
  int exit_code;
  std::vector<std::string> expected;         ///< each must appear in the output (stderr + stdout)
};

std::vector<Case> Cases() {
  const std::string bad = "bad.json";
  std::vector<Case> c;
  auto scenario_case = [&](const std::string& name, const std::string& text, std::vector<std::string> expected) {
    c.push_back({"simulate: " + name, {{bad, text}}, {"simulate", "--scenario", bad, "--variant", "cv", "--out", "out", "--quiet"}, 3,
                 std::move(expected)});
  };
  // --- scenario files (simulate) ---
  c.push_back({"simulate: missing scenario file", {}, {"simulate", "--scenario", "nope.json", "--variant", "cv", "--out", "out"}, 3,
               {"nope.json", "cannot open"}});
  scenario_case("empty scenario file", "", {"bad.json", "invalid JSON"});
  scenario_case("truncated JSON", kScenario.substr(0, 120), {"bad.json:", "invalid JSON"});
  scenario_case("not an object", "[1, 2, 3]", {"bad.json", "must be an object"});
  scenario_case("non-numeric duration", Replace(kScenario, "\"duration_s\": 2.0", "\"duration_s\": \"two\""),
                {"bad.json", "duration_s", "must be a number"});
  scenario_case("NaN literal", Replace(kScenario, "\"speed_mps\": 25.0,", "\"speed_mps\": NaN,"), {"bad.json:", "invalid JSON"});
  scenario_case("overflowing number (inf)", Replace(kScenario, "\"dx_m\": 40.0", "\"dx_m\": 1e999"),
                {"bad.json", "invalid JSON", "number overflow"});
  scenario_case("zero time step", Replace(kScenario, "\"time_step_s\": 0.1", "\"time_step_s\": 0"),
                {"bad.json", "time_step_s", "must be in [0.01, 0.5]"});
  scenario_case("negative duration", Replace(kScenario, "\"duration_s\": 2.0", "\"duration_s\": -2"),
                {"bad.json", "duration_s", "must be in"});
  scenario_case("a million-second duration", Replace(kScenario, "\"duration_s\": 2.0", "\"duration_s\": 1e6"),
                {"bad.json", "duration_s", "3600"});
  scenario_case("duration not a whole number of steps", Replace(kScenario, "\"duration_s\": 2.0", "\"duration_s\": 2.05"),
                {"bad.json", "duration_s", "whole number of time steps"});
  scenario_case("negative lane width", Replace(kScenario, "\"lane_width_m\": 3.75", "\"lane_width_m\": -3.75"),
                {"bad.json", "road.lane_width_m", "must be in"});
  scenario_case("ego lane beyond the road", Replace(kScenario, "\"lane\": 2, \"speed_mps\"", "\"lane\": 5, \"speed_mps\""),
                {"bad.json", "ego.lane"});
  scenario_case("unknown key (wrong units)", Replace(kScenario, "\"speed_mps\": 25.0, \"target_lane\"", "\"speed_mps\": 25.0, \"speed_kph\": 90, \"target_lane\""),
                {"bad.json", "ego", "speed_kph", "unknown key"});
  scenario_case("integer expected", Replace(kScenario, "\"lane_count\": 3", "\"lane_count\": 2.5"),
                {"bad.json", "road.lane_count", "must be an integer"});
  scenario_case("overlapping vehicles", Replace(kScenario, "\"dx_m\": 40.0", "\"dx_m\": 1.0"),
                {"bad.json", "agents[0].dx_m", "overlaps the ego"});
  scenario_case("event for a missing agent", Replace(kScenario, "\"agent\": 1", "\"agent\": 7"),
                {"bad.json", "events[0].agent", "no agent with id 7"});
  scenario_case("bad family range", Replace(kScenario, "[-2.0, 2.0]", "[2.0, -2.0]"),
                {"bad.json", "family.gap_offset_m", "min <= max"});
  scenario_case("required key missing", Replace(kScenario, "\"name\": \"tiny\",", ""), {"bad.json", "name", "is required"});
  c.push_back({"simulate: scenario is a folder", {{"adir/x", "x"}}, {"simulate", "--scenario", "adir", "--variant", "cv", "--out", "out"}, 3,
               {"adir"}});
  c.push_back({"simulate: --seed of a scenario without a family", {{bad, Replace(kScenario, ",\n  \"family\": {\"gap_offset_m\": [-2.0, 2.0]}", "")}},
               {"simulate", "--scenario", bad, "--variant", "cv", "--seed", "3", "--out", "out"}, 3, {"bad.json", "family"}});
  // --- command lines (simulate) ---
  c.push_back({"simulate: --out under a regular file", {{"afile", "x"}}, {"simulate", "--variant", "cv", "--out", "afile/sub"}, 2,
               {"afile/sub", "'afile' is a file, not a folder"}});
  c.push_back({"simulate: --out where no file can be made", {}, {"simulate", "--variant", "cv", "--out", "/proc/safelane-out"}, 2,
               {"/proc/safelane-out", "cannot create a file in '/proc'"}});
  c.push_back({"simulate: --out a folder of the user's", {{"mine/notes.txt", "x"}}, {"simulate", "--variant", "cv", "--out", "mine"}, 2,
               {"'mine' exists and is not a simulate result folder"}});
  c.push_back({"simulate: unknown variant", {}, {"simulate", "--variant", "lqr", "--out", "out"}, 2, {"--variant", "lqr"}});
  c.push_back({"simulate: non-numeric seed", {}, {"simulate", "--seed", "abc", "--out", "out"}, 2, {"--seed", "abc"}});
  c.push_back({"simulate: unknown models", {}, {"simulate", "--models", "big", "--out", "out"}, 2, {"--models", "big"}});
  c.push_back({"simulate: unknown option", {}, {"simulate", "--speed", "3"}, 2, {"--speed"}});
  c.push_back({"cli: no subcommand", {}, {}, 2, {"subcommand"}});
  c.push_back({"cli: unknown subcommand", {}, {"fly"}, 2, {"fly"}});
  // --- benchmark closed-loop ---
  auto mc = [](std::vector<std::string> extra) {
    std::vector<std::string> a = {"benchmark", "closed-loop", "--variant", "cv", "--json", "mc.json", "--quiet"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  c.push_back({"closed-loop: --json where no file can be made", {},
               {"benchmark", "closed-loop", "--variant", "cv", "--episodes", "1", "--json", "/proc/x.json", "-q"}, 2,
               {"/proc/x.json", "cannot create a file in '/proc'"}});
  c.push_back({"closed-loop: --duration too short for the family", {}, mc({"--episodes", "1", "--scenario", "lane-change", "--duration", "1"}), 3,
               {"--duration", "does not fit in 1", "target_lane_time_s", "is after the end"}});
  c.push_back({"closed-loop: zero episodes", {}, mc({"--episodes", "0"}), 3, {"--episodes", "must be in [1, 1000000]"}});
  c.push_back({"closed-loop: zero jobs", {}, mc({"--episodes", "1", "--jobs", "0"}), 3, {"--jobs", "must be in [1, 256]"}});
  c.push_back({"closed-loop: negative seed", {}, mc({"--episodes", "1", "--seed", "-4"}), 3, {"--seed", "must be >= 0"}});
  c.push_back({"closed-loop: non-numeric episodes", {}, mc({"--episodes", "many"}), 2, {"--episodes", "many"}});
  // Options that need a result file, without --json: the library's field names become the flags.
  const std::vector<std::string> no_json = {"benchmark", "closed-loop", "--variant", "cv", "--episodes", "1", "-q"};
  auto without_json = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = no_json;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  c.push_back({"closed-loop: --shard without --json", {}, without_json({"--shard", "0/2"}), 3,
               {"--shard: needs --json (the shard's partial result is written there)"}});
  c.push_back({"closed-loop: --resume without --json", {}, without_json({"--resume"}), 3,
               {"--resume: needs --json (the journal is kept beside it, its name with .partial.jsonl added)"}});
  c.push_back({"closed-loop: --max-new-episodes without --json", {}, without_json({"--max-new-episodes", "1"}), 3,
               {"--max-new-episodes: needs --json (its journal keeps the episodes run)"}});
  c.push_back({"closed-loop: scenario without a family", {{bad, Replace(kScenario, ",\n  \"family\": {\"gap_offset_m\": [-2.0, 2.0]}", "")}},
               mc({"--episodes", "1", "--scenario", bad}), 3, {"--scenario", "no randomised family"}});
  c.push_back({"closed-loop: bad scenario file", {{bad, "{"}}, mc({"--episodes", "1", "--scenario", bad}), 3, {"bad.json:", "invalid JSON"}});
  // --- benchmark nmpc ---
  c.push_back({"nmpc: zero steps", {}, {"benchmark", "nmpc", "--steps", "0", "--json", "n.json"}, 3, {"--steps", "must be >= 1"}});
  c.push_back({"nmpc: zero time limit", {}, {"benchmark", "nmpc", "--time-limit-s", "0", "--json", "n.json"}, 3, {"--time-limit-s", "must be > 0"}});
  c.push_back({"nmpc: zero repeats", {}, {"benchmark", "nmpc", "--cold-repeats", "0", "--json", "n.json"}, 3, {"--cold-repeats"}});
  c.push_back({"nmpc: malformed --ipopt", {}, {"benchmark", "nmpc", "--ipopt", "max_iter", "--json", "n.json"}, 3,
               {"--ipopt", "name=value"}});
  c.push_back({"nmpc: unknown Ipopt option", {}, {"benchmark", "nmpc", "--steps", "1", "--cold-repeats", "1", "--ipopt", "no_such_option=3", "--json", "n.json"}, 3,
               {"no_such_option"}});
  // An output file that cannot be written is refused before the run, not after it.
  c.push_back({"nmpc: JSON in a missing folder", {}, {"benchmark", "nmpc", "--json", "no/n.json"}, 2,
               {"--json", "no/n.json", "no folder 'no'"}});
  c.push_back({"nmpc: JSON path is a folder", {{"d", "<dir>"}}, {"benchmark", "nmpc", "--json", "d"}, 2, {"--json", "is a folder"}});
  // --- plant ---
  c.push_back({"plant: zero time step", {}, {"plant", "--dt", "0", "--out", "p"}, 3, {"--dt", "must be in"}});
  c.push_back({"plant: negative speed", {}, {"plant", "--speed", "-5", "--out", "p"}, 3, {"--speed", "must be > 0"}});
  c.push_back({"plant: NaN speed", {}, {"plant", "--speed", "nan", "--out", "p"}, 3, {"--speed"}});
  c.push_back({"plant: infinite braking", {}, {"plant", "--brake", "inf", "--out", "p"}, 3, {"--brake"}});
  c.push_back({"plant: a hundred million steps", {}, {"plant", "--duration", "1e6", "--dt", "0.01", "--out", "p"}, 3,
               {"--duration", "steps"}});
  c.push_back({"plant: unknown tyre", {}, {"plant", "--tyre", "slick", "--out", "p"}, 2, {"--tyre", "slick"}});
  // --- configuration files (--config) and merge's shard files ---
  c.push_back({"config: a number beyond double", {{"c.json", R"({"closed_loop": {"controller": {"mpc": {"step_s": 1e999}}}})"}},
               {"simulate", "--variant", "cv", "--config", "c.json", "--out", "out"}, 3, {"c.json", "invalid JSON"}});
  c.push_back({"config: truncated", {{"c.json", R"({"closed_loop": {"seed": )"}},
               {"plant", "--config", "c.json", "--out", "p"}, 3, {"c.json:1", "invalid JSON"}});
  c.push_back({"config: unknown key", {{"c.json", R"({"vehicle": {"masss_kg": 1200}})"}},
               {"plant", "--config", "c.json", "--out", "p"}, 3, {"c.json", "vehicle.masss_kg"}});
  c.push_back({"config: wrong type", {{"c.json", R"({"vehicle": {"mass_kg": "heavy"}})"}},
               {"plant", "--config", "c.json", "--out", "p"}, 3, {"c.json", "vehicle.mass_kg"}});
  c.push_back({"config: a section the command does not read", {{"c.json", R"({"rai": {"field_amplitude": 2.0}})"}},
               {"simulate", "--variant", "cv", "--config", "c.json", "--out", "out"}, 3, {"c.json", "\"rai\" is not read", "closed_loop"}});
  c.push_back({"config: missing file", {}, {"plant", "--config", "none.json", "--out", "p"}, 3, {"none.json", "cannot open"}});
  c.push_back({"config: check a file with an absurd horizon",
               {{"c.json", R"({"closed_loop": {"controller": {"mpc": {"horizon_steps": 1000000}}}})"}},
               {"config", "--check", "c.json"}, 3, {"c.json", "horizon_steps"}});
  c.push_back({"merge: a number beyond double in a shard", {{"s.json", R"({"format": "x", "n": 1e999})"}},
               {"merge", "m.json", "s.json"}, 3, {"s.json", "not valid JSON"}});
  c.push_back({"merge: a truncated evaluation shard",
               {{"s.json", R"({"format": "safelane-evaluation-shard", "shard": "0/1"})"}},
               {"merge", "m.json", "s.json"}, 3, {"s.json", "not an evaluation shard"}});
  c.push_back({"merge: an empty file", {{"s.json", ""}}, {"merge", "m.json", "s.json"}, 3, {"s.json"}});
  // --- generate-dataset ---
  auto gen = [](std::vector<std::string> extra) {
    std::vector<std::string> a = {"generate-dataset", "--out", "data", "--quiet"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  c.push_back({"generate-dataset: zero episodes", {}, gen({"--episodes", "0"}), 3, {"episodes", "must be in [1, 100000]"}});
  c.push_back({"generate-dataset: zero duration", {}, gen({"--duration", "0"}), 3, {"duration_s", "must be in"}});
  c.push_back({"generate-dataset: zero lanes", {}, gen({"--lanes", "0"}), 3, {"lane_count"}});
  c.push_back({"generate-dataset: negative lane width", {}, gen({"--lane-width", "-3"}), 3, {"lane_width_m"}});
  c.push_back({"generate-dataset: density range reversed", {}, gen({"--density", "40", "10"}), 3, {"density"}});
  c.push_back({"generate-dataset: one density value", {}, gen({"--density", "40"}), 2, {"--density"}});
  c.push_back({"generate-dataset: NaN density", {}, gen({"--density", "nan", "nan"}), 3, {"density"}});
  // --- train (bad data, bad settings) ---
  auto train = [](std::vector<std::string> extra) {
    std::vector<std::string> a = {"train", "--out", "m.json", "--quiet", "--epochs", "1"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  c.push_back({"train: --out where no file can be made", {{"d/1.csv", SubsetTracks(4, 60)}},
               {"train", "--data", "d", "--out", "/proc/m.json", "--quiet", "--epochs", "1"}, 2,
               {"/proc/m.json", "cannot create a file in '/proc'"}});
  c.push_back({"train: missing data folder", {}, train({"--data", "nowhere"}), 3, {"nowhere"}});
  c.push_back({"train: empty data folder", {{"empty", "<dir>"}}, train({"--data", "empty"}), 3, {"empty", "no .csv track files"}});
  c.push_back({"train: empty track file", {{"d/1.csv", ""}}, train({"--data", "d"}), 3, {"1.csv", "empty file"}});
  c.push_back({"train: header only", {{"d/1.csv", kSubsetHeader}}, train({"--data", "d"}), 3, {"d"}});
  c.push_back({"train: missing column", {{"d/1.csv", "Vehicle_ID,Frame_ID,local_x(m)\n1,2,3\n"}}, train({"--data", "d"}), 3,
               {"1.csv:1", "missing column 'local_y(m)'"}});
  c.push_back({"train: truncated line", {{"d/1.csv", SubsetTrack(30) + "1002,130,100,0,5.5"}}, train({"--data", "d"}), 3,
               {"1.csv:32", "expected 12 fields, found 5"}});
  c.push_back({"train: non-numeric value", {{"d/1.csv", SubsetTrack(10) + SubsetRow(110, "left") + SubsetTrack(5).substr(kSubsetHeader.size())}},
               train({"--data", "d"}), 3, {"1.csv:12", "local_x(m)", "left"}});
  c.push_back({"train: NaN value", {{"d/1.csv", SubsetTrack(3) + SubsetRow(103, "nan")}}, train({"--data", "d"}), 3,
               {"1.csv:5", "local_x(m)", "nan"}});
  c.push_back({"train: infinite value", {{"d/1.csv", SubsetTrack(3) + SubsetRow(103, "5.5", "inf")}}, train({"--data", "d"}), 3,
               {"1.csv:5", "local_y(m)"}});
  c.push_back({"train: official export with wrong columns", {{"o.csv", "Vehicle_ID,Frame_ID,Local_X,Local_Y\n1,2,3,4\n"}},
               train({"--data", "o.csv"}), 3, {"o.csv:1", "missing column"}});
  c.push_back({"train: zero batch", {{"d/1.csv", SubsetTrack(60)}}, train({"--data", "d", "--batch", "0"}), 3, {"batch_size", "at least 1"}});
  c.push_back({"train: negative learning rate", {{"d/1.csv", SubsetTrack(60)}}, train({"--data", "d", "--lr", "-1"}), 3, {"learning_rate"}});
  c.push_back({"train: zero hidden units", {{"d/1.csv", SubsetTrack(60)}}, train({"--data", "d", "--encoder-hidden", "0"}), 3,
               {"encoder_hidden"}});
  c.push_back({"train: resume without a checkpoint", {{"d/1.csv", SubsetTrack(60)}}, train({"--data", "d", "--resume"}), 3,
               {"m.json.checkpoint", "no checkpoint"}});
  c.push_back({"train: corrupt checkpoint", {{"d/1.csv", SubsetTracks(30, 90)}, {"m.json.checkpoint", "{\"format\": \"safelane-training-check"}},
               train({"--data", "d", "--resume"}), 3, {"m.json.checkpoint", "corrupt checkpoint"}});
  c.push_back({"train: model file in a missing folder", {{"d/1.csv", SubsetTrack(60)}},
               {"train", "--data", "d", "--model", "nio", "--out", "no/m.json", "--quiet"}, 2, {"--out", "no folder 'no'"}});
  c.push_back({"train: unknown model kind", {}, train({"--data", "d", "--model", "gru"}), 2, {"--model", "gru"}});
  // --- evaluate / model files ---
  auto eval = [](const std::string& model) {
    return std::vector<std::string>{"evaluate", "--data", "d", "--model", model, "--json", "e.json", "--quiet"};
  };
  const std::string track = SubsetTrack(60);
  c.push_back({"evaluate: JSON in a missing folder", {{"d/1.csv", track}},
               {"evaluate", "--data", "d", "--model", "cv", "--json", "no/e.json"}, 2, {"--json", "no folder 'no'"}});
  c.push_back({"evaluate: unknown model name", {{"d/1.csv", track}}, eval("lstm-nowhere"), 3, {"lstm-nowhere", "no such model file"}});
  c.push_back({"evaluate: empty model file", {{"d/1.csv", track}, {"m.json", ""}}, eval("m.json"), 3, {"m.json", "not valid JSON"}});
  c.push_back({"evaluate: truncated model file", {{"d/1.csv", track}, {"m.json", "{\"format\": \"safelane-prediction-model\", \"format_"}},
               eval("m.json"), 3, {"m.json", "not valid JSON"}});
  c.push_back({"evaluate: not a model file", {{"d/1.csv", track}, {"m.json", kScenario}}, eval("m.json"), 3, {"m.json", "not a safelane prediction model"}});
  c.push_back({"evaluate: other format version", {{"d/1.csv", track}, {"m.json", R"({"format":"safelane-prediction-model","format_version":9,"content":{}})"}},
               eval("m.json"), 3, {"m.json", "version 9"}});
  c.push_back({"evaluate: checksum mismatch", {{"d/1.csv", track},
               {"m.json", R"({"format":"safelane-prediction-model","format_version":1,"checksum_fnv1a64":"0000000000000000","content":{"name":"x"}})"}},
               eval("m.json"), 3, {"m.json", "checksum mismatch"}});
  auto model_case = [&](const std::string& name, const std::function<void(nlohmann::json&)>& change,
                        std::vector<std::string> expected) {
    c.push_back({"evaluate: " + name, {{"d/1.csv", track}, {"m.json", ModelWith(change)}}, eval("m.json"), 3, std::move(expected)});
  };
  model_case("negative hidden size", [](nlohmann::json& m) { m["architecture"]["nio_hidden"] = -3; },
             {"m.json", "nio_hidden", "at least 1"});
  model_case("absurd hidden size", [](nlohmann::json& m) { m["architecture"]["nio_hidden"] = 200000000; },
             {"m.json", "nio_hidden", "at most"});
  model_case("fractional feature count", [](nlohmann::json& m) { m["architecture"]["features"] = 9.5; },
             {"m.json", "features", "must be an integer"});
  model_case("zero normalisation scale", [](nlohmann::json& m) { m["normalisation"]["input_std"][2] = 0.0; },
             {"m.json", "input_std[2]"});
  model_case("weight beyond a float", [](nlohmann::json& m) { m["parameters"][0]["values"][5] = 1e300; },
             {"m.json", "nio.hidden.W", "not a finite float"});
  model_case("weight not a number", [](nlohmann::json& m) { m["parameters"][1]["values"][0] = "x"; }, {"m.json", "malformed model file"});
  model_case("missing weights", [](nlohmann::json& m) { m["parameters"].erase(1); }, {"m.json", "weight blocks"});
  model_case("unknown kind", [](nlohmann::json& m) { m["kind"] = "gru"; }, {"m.json", "unknown 'gru'"});
  model_case("protocol with zero stride", [](nlohmann::json& m) { m["protocol"]["frame_stride"] = 0; }, {"m.json", "frame_stride"});
  c.push_back({"evaluate: model file is a folder", {{"d/1.csv", track}, {"mdir/x", "x"}}, eval("mdir"), 3, {"mdir"}});
  c.push_back({"evaluate: unknown split", {{"d/1.csv", track}}, {"evaluate", "--data", "d", "--model", "cv", "--split", "dev"}, 2, {"--split", "dev"}});
  c.push_back({"evaluate: missing data", {}, {"evaluate", "--data", "none", "--model", "cv", "--json", "e.json"}, 3, {"none"}});
  return c;
}

}  // namespace

namespace {
void RunCases(const std::string& prefix) {
  int n = 0;
  for (const Case& k : Cases()) {
    if (k.name.rfind(prefix, 0) != 0) continue;
    ++n;
    DYNAMIC_SECTION(k.name) {
      TempDir dir("bad-input");
      for (const auto& [rel, content] : k.files) {
        if (content == "<dir>")
          std::filesystem::create_directories(dir.path() / rel);
        else
          WriteText(dir.path() / rel, content);
      }
      const std::vector<std::string> before = dir.Listing();
      const auto r = RunCli(dir.path(), k.args);
      INFO("case: " << k.name << "\nstderr: " << r.err << "\nstdout: " << r.out.substr(0, 2000));
      CHECK(r.exit_code == k.exit_code);
      const std::string all = r.err + r.out;
      for (const std::string& e : k.expected) CHECK_THAT(all, Catch::Contains(e));
      CHECK(dir.Listing() == before);  // no output file or folder, complete or partial
    }
  }
  REQUIRE(n > 0);
}
}  // namespace

// One test per entry point; each runs its table of cases.
TEST_CASE("bad input: simulate (scenario files and options)", "[integration][reliability]") { RunCases("simulate: "); }
TEST_CASE("bad input: the command line itself", "[integration][reliability]") { RunCases("cli: "); }
TEST_CASE("bad input: benchmark closed-loop", "[integration][reliability]") { RunCases("closed-loop: "); }
TEST_CASE("bad input: benchmark nmpc", "[integration][reliability]") { RunCases("nmpc: "); }
TEST_CASE("bad input: plant", "[integration][reliability]") { RunCases("plant: "); }
TEST_CASE("bad input: generate-dataset", "[integration][reliability]") { RunCases("generate-dataset: "); }
TEST_CASE("bad input: train (NGSIM data, settings, checkpoints)", "[integration][reliability]") { RunCases("train: "); }
TEST_CASE("bad input: evaluate (model files, data)", "[integration][reliability]") { RunCases("evaluate: "); }
TEST_CASE("bad input: configuration files", "[integration][reliability]") { RunCases("config: "); }
TEST_CASE("bad input: merge (shard files)", "[integration][reliability]") { RunCases("merge: "); }

TEST_CASE("the short quiet flag is accepted wherever docs/cli.md lists it", "[integration][reliability]") {
  // benchmark closed-loop and merge took only --quiet.
  TempDir dir("quiet");
  const auto bench = RunCli(dir.path(), {"benchmark", "closed-loop", "--scenario", "lane-change", "--variant", "cv",
                                         "--episodes", "1", "--duration", "2", "--json", "mc.json", "-q"});
  INFO(bench.err);
  CHECK(bench.exit_code == 0);
  CHECK(bench.out.empty());
  const auto merge = RunCli(dir.path(), {"merge", "--help"});
  CHECK_THAT(merge.out, Catch::Contains("-q,--quiet") || Catch::Contains("--quiet,-q"));
}

TEST_CASE("the base scenario and family member 0 are told apart in the results", "[integration][reliability]") {
  // Both have seed 0; the base scenario recorded seed -1 in the combined summary and 0 per run.
  TempDir dir("member");
  const auto base = RunCli(dir.path(), {"simulate", "--scenario", "lane-change", "--variant", "cv", "--out", "base", "-q"});
  const auto m0 = RunCli(dir.path(), {"simulate", "--scenario", "lane-change", "--variant", "cv", "--seed", "0", "--out", "m0", "-q"});
  REQUIRE(base.exit_code == 0);
  REQUIRE(m0.exit_code == 0);
  const auto read = [&](const std::string& rel) { return nlohmann::json::parse(safelane::test::ReadAll(dir.path() / rel)); };
  // at(): a missing key is an error, not a null.
  CHECK(read("base/summary.json").at("settings").at("member").is_null());
  CHECK(read("base/lane-change/cv/summary.json").at("member").is_null());
  CHECK(read("base/lane-change/cv/summary.json").at("seed").is_null());
  CHECK(read("m0/summary.json").at("settings").at("member") == 0);
  CHECK(read("m0/lane-change#0/cv/summary.json").at("member") == 0);
  CHECK(read("m0/lane-change#0/cv/summary.json").at("seed") == 0);
}

TEST_CASE("train prints its results table on stdout, progress on stderr", "[integration][reliability]") {
  // It printed the table to stderr (docs/cli.md: results on stdout, as evaluate does).
  TempDir dir("train-stdout");
  WriteText(dir.path() / "d" / "1.csv", SubsetTracks(30, 90));  // enough windows for every split
  const auto r = RunCli(dir.path(), {"train", "--data", "d", "--model", "nio", "--out", "m.json", "--epochs", "1"});
  INFO("stderr: " << r.err << "\nstdout: " << r.out);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("| RMSE [m] |"));
  CHECK_THAT(r.out, Catch::Contains("wrote m.json"));
  CHECK_FALSE(Catch::Contains("| RMSE [m] |").match(r.err));
}

TEST_CASE("simulate replaces its --out whole and only when the run is complete", "[integration][reliability]") {
  namespace fs = std::filesystem;
  TempDir dir("atomic-out");
  const std::vector<std::string> lc = {"simulate", "--scenario", "lane-change", "--quiet", "--out", "res", "--variant"};
  auto with = [&](const std::string& v) { auto a = lc; a.push_back(v); return a; };
  REQUIRE(RunCli(dir.path(), with("cv")).exit_code == 0);
  REQUIRE(fs::is_directory(dir.path() / "res" / "lane-change" / "cv"));
  fs::create_directories(dir.path() / "res" / "lane-change" / "stale");  // a variant of an older run
  REQUIRE(RunCli(dir.path(), with("nio")).exit_code == 0);
  CHECK(fs::is_directory(dir.path() / "res" / "lane-change" / "nio"));
  CHECK_FALSE(fs::exists(dir.path() / "res" / "lane-change" / "stale"));  // not drawn beside the new run
  CHECK_FALSE(fs::exists(dir.path() / "res" / "lane-change" / "cv"));
  CHECK_FALSE(fs::exists(dir.path() / "res.partial"));

  // Stopped by SIGTERM half a second into a 4 s run: the earlier result stays as it was, a new
  // folder does not appear, and only the .partial folder says a run was under way.
  for (const std::string out : {"res", "fresh"}) {
    const std::string cmd = "cd " + safelane::test::Quote(dir.path().string()) + " && timeout -s TERM 0.5 " +
                            safelane::test::Quote(SAFELANE_CLI_PATH) + " simulate --scenario all --variant all --quiet --out " +
                            out + " >/dev/null 2>&1";
    const int status = std::system(cmd.c_str());
    INFO(out);
    CHECK(WEXITSTATUS(status) == 124);  // timeout's code: the run was stopped, not finished
  }
  CHECK(fs::is_directory(dir.path() / "res" / "lane-change" / "nio"));
  CHECK_FALSE(fs::exists(dir.path() / "res" / "emergency-braking"));
  CHECK_FALSE(fs::exists(dir.path() / "fresh"));
}
