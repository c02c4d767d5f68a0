#pragma once
// Parallel work in forked worker processes (Ipopt and MUMPS are not thread-safe, docs/mpc.md):
// worker w runs items todo[w], todo[w + jobs], ... and writes one JSON line per item to a pipe;
// the parent reads the pipes as the lines arrive. Used by the Monte-Carlo sweep and by
// `safelane analyze`.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace safelane {

/// Runs `todo` in `jobs` forked worker processes (items todo[w], todo[w + jobs], ... in
/// worker w) and hands every finished record to `on_record` in the parent as it arrives.
/// `run_item` returns one JSON object as one line of text ending in a newline.
void RunInWorkers(const std::vector<int>& todo, int jobs, const std::function<std::string(int)>& run_item,
                  const std::function<void(nlohmann::json)>& on_record);

}  // namespace safelane
