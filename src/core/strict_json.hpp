#pragma once
// Strict reading of JSON input: the text parsed with errors naming the source and line, and an
// object whose every key a reader asks for is remembered, so that the first key it never asked
// for is reported and a misspelt or misplaced field is an error naming it instead of a value
// silently ignored. Private to src/ (nlohmann/json stays out of the public headers). Used by the
// configuration reader (src/experiment/config.cpp) and the scenario reader
// (src/traffic/scenario.cpp), which word the errors of unknown keys in their own exception types.
#include <algorithm>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>

#include "safelane/core/error.hpp"

namespace safelane::detail {

/// `text` parsed; bad JSON is an InputError naming `source` and the line of the error.
inline nlohmann::json ParseJsonText(const std::string& text, const std::string& source) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    long line = 1;  // the parser reports a byte offset
    for (std::size_t i = 0; i < std::min<std::size_t>(e.byte, text.size()); ++i) line += text[i] == '\n';
    throw InputError(source, line, std::string("invalid JSON: ") + e.what());
  } catch (const nlohmann::json::exception& e) {  // e.g. out_of_range 406: a number too large for a double (1e999)
    throw InputError(source, 0, std::string("invalid JSON: ") + e.what());
  }
}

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
