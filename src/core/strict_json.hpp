#pragma once
// Strict reading of a JSON object: every key a reader asks for is remembered, and the first key
// it never asked for is reported, so that a misspelt or misplaced field is an error naming it
// instead of a value silently ignored. Private to src/ (nlohmann/json stays out of the public
// headers). Used by the configuration reader (src/experiment/config.cpp) and the scenario reader
// (src/traffic/scenario.cpp), which word the errors in their own exception types.
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>

namespace safelane::detail {

class StrictJsonObject {
 public:
  /// `object` must outlive the reader. It need not be an object: a non-object has no keys (the
  /// callers check the type first, each with its own message).
  explicit StrictJsonObject(const nlohmann::json& object) : j_(object) {}

  const nlohmann::json& json() const { return j_; }

  /// The value of `key`, or nullptr when it is absent; either way `key` counts as known.
  const nlohmann::json* Find(const std::string& key) {
    known_.insert(key);
    const auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }

  /// The first key, in the object's order, that Find was never asked for.
  std::optional<std::string> FirstUnknownKey() const {
    if (!j_.is_object()) return std::nullopt;
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!known_.count(it.key())) return it.key();
    return std::nullopt;
  }

 private:
  const nlohmann::json& j_;
  std::set<std::string> known_;
};

}  // namespace safelane::detail
