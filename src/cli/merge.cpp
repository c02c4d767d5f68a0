// `safelane merge OUT.json SHARD.json...`: combines the partial results of
// `benchmark closed-loop --shard I/N --json SHARD.json` into exactly the result file an unsharded
// run writes (apart from timings and the execution record; with every episode's record, and
// those as CSV in OUT.episodes.csv for an OUT.json), after checking that the shards
// belong to one sweep and that none is missing or given twice (docs/scaling.md).
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "experiment/evaluation_shards.hpp"
#include "safelane/core/error.hpp"
#include "safelane/core/io.hpp"
#include "experiment/sweep.hpp"

namespace safelane::cli {
namespace {

struct MergeOptions {
  std::string out;
  std::vector<std::string> shards;
  bool quiet = false;
};

nlohmann::json ReadJsonFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "cannot open the shard file");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {  // syntax, or a number beyond double (1e999)
    throw InputError(path, 0, std::string("not valid JSON (a truncated or unfinished file?): ") + e.what());
  }
}

int RunMerge(const MergeOptions& o) {
  std::vector<std::pair<std::string, nlohmann::json>> shards;
  for (const std::string& path : o.shards) {
    if (path == o.out) throw InvalidParameter("OUT", "the output file is also given as a shard: " + path);
    shards.emplace_back(path, ReadJsonFile(path));
  }
  if (!shards.empty() && IsEvaluationShard(shards.front().second)) {
    const nlohmann::json out = MergeEvaluationShards(shards);
    WriteFileAtomically(o.out, [&](std::ostream& os) { os << out.dump(2) << '\n'; });
    if (!o.quiet)
      std::printf("merged %zu evaluation shard(s) of %s on %s -> %s\n", shards.size(), out["model"].get<std::string>().c_str(),
                  out["data"].get<std::string>().c_str(), o.out.c_str());
    return kExitOk;
  }
  const MergedShards m = MergeShards(shards);
  nlohmann::json out = AggregateSweep(m.identity, m.scenario_definition, m.records, o.out);
  double wall_s = 0.0;
  for (const auto& e : m.shard_executions)
    if (e.is_object() && e.contains("wall_s") && e["wall_s"].is_number()) wall_s += e["wall_s"].get<double>();
  out["provenance"] = m.provenance;
  // The shards' recorded configuration (the same in all: it is part of the sweep's identity).
  if (!shards.empty() && shards.front().second.contains("config")) out["config"] = shards.front().second["config"];
  if (!shards.empty() && shards.front().second.contains("depends_on_wall_clock"))
    out["depends_on_wall_clock"] = shards.front().second["depends_on_wall_clock"];
  out["execution"] = {{"merged_shards", static_cast<int>(shards.size())}, {"shards", m.shard_executions},
                      {"wall_s", wall_s}};
  out["wall_s"] = wall_s;  // total over the shards
  WriteFileAtomically(EpisodeRecordsCsvPath(o.out),
                      [&](std::ostream& os) { os << EpisodeRecordsCsv(m.identity.variants, m.records); });
  WriteFileAtomically(o.out, [&](std::ostream& os) { os << SweepResultText(out); });
  if (!o.quiet)
    std::printf("merged %zu shard(s) of %s (%d episodes, seed %lld) -> %s\n", shards.size(), m.identity.scenario.c_str(),
                m.identity.episodes, m.identity.seed, o.out.c_str());
  return out["errors"].empty() ? kExitOk : kExitFailure;
}

}  // namespace

static const SubcommandRegistrar kMerge("merge", [](CLI::App& app, Runner& run) {
  auto opts = std::make_shared<MergeOptions>();
  CLI::App* sub = app.add_subcommand(
      "merge", "Combine the shards of a Monte-Carlo sweep (benchmark closed-loop --shard) or of an evaluation (evaluate --shard) into one result");
  sub->add_option("OUT", opts->out, "Result file to write (the same JSON as an unsharded run)")->required();
  sub->add_option("SHARD", opts->shards, "The shard files, all N of them, any order")->required();
  AddVerbosityFlags(sub, opts->quiet);
  sub->footer("Example:\n"
              "  for i in 0 1 2 3; do safelane benchmark closed-loop --episodes 400 --shard $i/4 --json mc-$i.json; done\n"
              "  safelane merge mc.json mc-0.json mc-1.json mc-2.json mc-3.json\n"
              "  safelane merge eval.json eval-0.json eval-1.json   # shards of evaluate --shard I/2");
  sub->callback([opts, &run] { run = [opts] { return RunMerge(*opts); }; });
});

}  // namespace safelane::cli
