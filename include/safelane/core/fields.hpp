#pragma once
// How a parameter struct declares its fields once, next to them (in the style of Drake's
// Serialize(Archive*)): a static member template
//
//   template <typename Visitor, typename Self>
//   static void VisitFields(Visitor& v, Self& s) {   // Self: the struct, const or not
//     v("reaction_time_s", s.reaction_time_s);       // a field, under its name in files
//     v.Enum("kind", s.kind, FieldEnumNames<Kind>{{"gipps", Kind::kGipps}, ...});
//     v.Skip("on_step");                             // deliberately not in files (say why)
//   }
//
// Configuration files are written and read from this list (src/experiment/config.cpp), and so is
// `safelane config --defaults`; a test (tests/sim/test_config_fields.cpp) counts the struct's
// members and fails when one is neither visited nor skipped, so a new field cannot be left out of
// the files by forgetting a second list. A nested struct is visited as one field and declares its
// own list. Validation stays in each struct's Validate(prefix), which names the dotted key.
#include <utility>
#include <vector>

namespace safelane {

/// The names of an enum's values in files, in the order `config --defaults` lists them.
template <typename E>
using FieldEnumNames = std::vector<std::pair<const char*, E>>;

}  // namespace safelane
