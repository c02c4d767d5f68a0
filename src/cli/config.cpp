// `safelane config`: prints the complete default configuration of a section (or of all
// sections) to start a configuration file from, and checks a configuration file
// (docs/configuration.md).
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "safelane/core/io.hpp"
#include "experiment/config_json.hpp"

namespace safelane::cli {
namespace {

struct ConfigCliOptions {
  std::string defaults, check, out;
  bool quiet = false;
};

int RunConfig(const ConfigCliOptions& o) {
  if (!o.check.empty()) {
    const ConfigFile f = LoadConfigFile(o.check);
    if (!o.quiet) {
      std::cout << o.check << ": ok (sections:";
      for (const std::string& name : f.SectionNames()) std::cout << " " << name;
      std::cout << ")\n";
    }
    return kExitOk;
  }
  const std::string text = DefaultConfig(o.defaults).dump(2) + "\n";
  if (o.out.empty()) {
    std::cout << text;
  } else {
    WriteFileAtomically(o.out, [&](std::ostream& os) { os << text; });
    if (!o.quiet) std::cerr << "wrote " << o.out << "\n";
  }
  return kExitOk;
}

}  // namespace

static const SubcommandRegistrar kConfig("config", [](CLI::App& app, Runner& run) {
  auto o = std::make_shared<ConfigCliOptions>();
  CLI::App* sub = app.add_subcommand("config", "Print the default configuration of a section, or check a configuration file");
  std::vector<std::string> sections = ConfigSectionNames();
  sections.push_back("all");
  auto* d = sub->add_option("--defaults", o->defaults, "Section to print: " + CLI::detail::join(sections, ", "))
                ->check(CLI::IsMember(sections));
  auto* c = sub->add_option("--check", o->check, "Configuration file to check (unknown keys, types, ranges)");
  d->excludes(c);
  sub->add_option("--out", o->out, "Write the defaults to this file instead of standard output")->check(kWritableFile);
  AddVerbosityFlags(sub, o->quiet);
  sub->footer(HelpFooter(
      "  safelane config --defaults all > my.json           # every section, edit what you need\n"
      "  safelane config --defaults closed_loop --out cl.json\n"
      "  safelane config --check my.json\n"
      "  safelane simulate --config my.json                 # use it"));
  sub->callback([o, d, c, &run] {
    if (!d->count() && !c->count()) throw CLI::RequiredError("--defaults or --check");
    run = [o] { return RunConfig(*o); };
  });
});

}  // namespace safelane::cli
