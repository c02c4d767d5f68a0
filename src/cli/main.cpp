// The safelane command-line program: subcommands for simulation, training, evaluation and
// benchmarks. Errors in the input are reported with the file, line or field and exit code 3.
#include <algorithm>
#include <iostream>

#include "cli/commands.hpp"
#include "safelane/core/error.hpp"
#include "safelane/core/version.hpp"

namespace safelane::cli {
std::vector<SubcommandEntry>& Subcommands() {
  static std::vector<SubcommandEntry> entries;  // function-local: safe from static-init order
  return entries;
}
}  // namespace safelane::cli

int main(int argc, char** argv) {
  using namespace safelane;
  CLI::App app{"safelane: safety-aware lane changes with LSTM prediction and nonlinear MPC"};
  app.require_subcommand(1);
  const BuildInfo& info = GetBuildInfo();
  app.set_version_flag("--version",
                       "safelane " + info.version + " (commit " + info.commit + ", " + info.compiler +
                           ", Ipopt " + info.ipopt_version + ", SUNDIALS " + info.sundials_version + ", NLopt " +
                           info.nlopt_version + ", Eigen " + info.eigen_version + ")");
  app.footer("Run 'safelane SUBCOMMAND --help' for a subcommand's options and examples.\n"
             "Exit codes: 0 ok, 1 run failed, 2 bad command line, 3 bad input file or value.");
  cli::Runner run;
  auto& subs = cli::Subcommands();
  std::sort(subs.begin(), subs.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  for (const auto& s : subs) s.registration(app, run);
  // CLI11 answers an unknown first word with "A subcommand is required": name it instead.
  if (argc > 1 && argv[1][0] != '-') {
    std::string known;
    bool found = false;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
      found = found || sub->get_name() == argv[1];
      known += (known.empty() ? "" : ", ") + sub->get_name();
    }
    if (!found) {
      std::cerr << "safelane: unknown subcommand '" << argv[1] << "' (one of: " << known << ")\n";
      return cli::kExitUsage;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return cli::kExitUsage;
  }
  try {
    return run ? run() : cli::kExitOk;
  } catch (const InvalidParameter& e) {
    std::cerr << "safelane: invalid parameter " << e.what() << "\n";
    return cli::kExitBadInput;
  } catch (const InputError& e) {
    std::cerr << "safelane: bad input " << e.what() << "\n";
    return cli::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "safelane: error: " << e.what() << "\n";
    return cli::kExitFailure;
  }
}
