#pragma once
// The weight blocks of a model file (docs/prediction.md, "Model files"): every parameter of a
// network as {"name", "rows", "cols", "values"} (column-major, floats written as the shortest
// decimal that reads back to the same float). One writer and one reader for the prediction
// networks (prediction/model.cpp) and the learned lane-change planner
// (planning/lstm_lane_change_planner.cpp).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "safelane/core/error.hpp"
#include "safelane/prediction/nn.hpp"

namespace safelane::detail {

/// A float as the shortest decimal that reads back to the same float (9 significant digits).
inline double CompactFloat(float f) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(f));
  return std::strtod(buf, nullptr);
}

inline nlohmann::json WeightBlocksJson(const nn::ParameterList<float>& params) {
  nlohmann::json weights = nlohmann::json::array();
  for (const auto* p : params) {
    std::vector<double> values(static_cast<std::size_t>(p->value.size()));
    for (Eigen::Index i = 0; i < p->value.size(); ++i) values[static_cast<std::size_t>(i)] = CompactFloat(p->value.data()[i]);
    weights.push_back({{"name", p->name}, {"rows", p->value.rows()}, {"cols", p->value.cols()}, {"values", values}});
  }
  return weights;
}

/// Reads `weights` into `params` (the network built from the file's architecture); every block
/// must match a parameter's name and shape, every value be a finite float. Errors name `path`.
inline void ReadWeightBlocks(const nlohmann::json& weights, const nn::ParameterList<float>& params, const std::string& path) {
  if (weights.size() != params.size())
    throw InputError(path, 0, "model has " + std::to_string(weights.size()) + " weight blocks, its architecture needs " +
                                  std::to_string(params.size()));
  for (std::size_t k = 0; k < params.size(); ++k) {
    const nlohmann::json& w = weights[k];
    auto* p = params[k];
    if (w.at("name") != p->name || w.at("rows") != p->value.rows() || w.at("cols") != p->value.cols())
      throw InputError(path, 0, "weight block " + std::to_string(k) + " ('" + w.at("name").get<std::string>() +
                                    "') does not match the architecture ('" + p->name + "' " +
                                    std::to_string(p->value.rows()) + "x" + std::to_string(p->value.cols()) + ")");
    const nlohmann::json& v = w.at("values");
    if (static_cast<Eigen::Index>(v.size()) != p->value.size())
      throw InputError(path, 0, "weight block '" + p->name + "' has the wrong number of values");
    for (Eigen::Index i = 0; i < p->value.size(); ++i) {
      const double x = v[static_cast<std::size_t>(i)].get<double>();
      if (!(std::abs(x) <= std::numeric_limits<float>::max()))  // also rejects NaN; a float cannot hold it
        throw InputError(path, 0, "weight block '" + p->name + "' value " + std::to_string(i) + " is not a finite float");
      p->value.data()[i] = static_cast<float>(x);
    }
  }
}

}  // namespace safelane::detail
