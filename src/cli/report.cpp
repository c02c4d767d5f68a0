// `safelane report FILE... --out DIR`: tables (Markdown, LaTeX booktabs) and figures (PDF, SVG,
// PNG at one- and two-column widths) from result files: Monte-Carlo results of `benchmark
// closed-loop` and `merge` (per variant and metric bootstrap intervals, counts with binomial
// intervals, paired comparisons against a baseline with Holm-corrected Wilcoxon tests) and
// `simulate` outputs (RAI over time, lateral position, speed), and tables only of the NMPC
// benchmark (`benchmark nmpc --json`) and of prediction accuracy (`evaluate --json`). The
// statistics, tables and figures are the project's Python package safelane.report
// (python/safelane/report, run with Debian's /usr/bin/python3 and its scipy, statsmodels and
// matplotlib); this file only finds and runs it and passes its exit code on (docs/closed-loop.md, "Statistics").
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "cli/common_options.hpp"

namespace safelane::cli {
namespace {

struct ReportOptions {
  std::vector<std::string> files;
  std::string out;
  bool allow_mixed = false;
  long long seed = 1;
  int resamples = 10000;
  std::string baseline = "cv";
  bool no_figures = false;
  bool quiet = false;
};

constexpr const char* kPython = "/usr/bin/python3";
constexpr const char* kPackageMain = "python/safelane/report/__main__.py";

int RunReport(const ReportOptions& o) {
  namespace fs = std::filesystem;
  if (o.resamples < 100 || o.resamples > 1000000) throw InvalidParameter("--resamples", "must be in [100, 1000000]");
  if (o.seed < 0) throw InvalidParameter("--seed", "must be >= 0");
  const std::string main_py = FindSourceFile(kPackageMain);
  if (main_py.empty())
    throw std::runtime_error(std::string(kPackageMain) + " not found (set SAFELANE_SOURCE_DIR to the source tree)");
  // <root>/python/safelane/report/__main__.py -> <root>/python on the module path.
  const std::string python_dir = fs::path(main_py).parent_path().parent_path().parent_path().string();
  std::vector<std::string> args = {kPython, "-m", "safelane.report"};
  args.insert(args.end(), o.files.begin(), o.files.end());
  args.insert(args.end(), {"--out", o.out, "--seed", std::to_string(o.seed), "--resamples", std::to_string(o.resamples),
                           "--baseline", o.baseline});
  if (o.allow_mixed) args.push_back("--allow-mixed");
  if (o.no_figures) args.push_back("--no-figures");
  if (o.quiet) args.push_back("--quiet");
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    const char* old = std::getenv("PYTHONPATH");
    const std::string path = old && *old ? python_dir + ":" + old : python_dir;
    setenv("PYTHONPATH", path.c_str(), 1);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(kPython, argv.data());
    std::fprintf(stderr, "safelane report: cannot run %s: %s (install Debian's python3)\n", kPython, std::strerror(errno));
    _exit(kExitFailure);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
  if (!WIFEXITED(status)) return kExitFailure;
  const int rc = WEXITSTATUS(status);
  return rc == kExitUsage || rc == kExitBadInput || rc == kExitOk ? rc : kExitFailure;
}

}  // namespace

static const SubcommandRegistrar kReport("report", [](CLI::App& app, Runner& run) {
  auto opts = std::make_shared<ReportOptions>();
  CLI::App* sub = app.add_subcommand(
      "report", "Tables (Markdown, LaTeX) and figures (PDF, SVG, PNG) with bootstrap intervals and paired tests from result files");
  sub->add_option("FILE", opts->files,
                  "Result files: Monte-Carlo JSON (benchmark closed-loop, merge, shards), simulate's summary.json / output folder, "
                  "benchmark nmpc --json or evaluate --json results")
      ->required();
  sub->add_option("--out", opts->out, "Folder to write (replaced if it holds an earlier report)")->required();
  sub->add_flag("--allow-mixed", opts->allow_mixed,
                "Combine results whose commit, configuration or scenario definition differ (warns instead of refusing)");
  sub->add_option("--seed", opts->seed, "Seed of the bootstrap resampling")->capture_default_str();
  sub->add_option("--resamples", opts->resamples, "Bootstrap resamples per interval")->capture_default_str();
  sub->add_option("--baseline", opts->baseline, "Variant the others are compared with on the same episodes (a name in the files)")
      ->check(CLI::Validator([](const std::string& v) { return IsValidVariantName(v) ? std::string() : "not a variant name: '" + v + "'"; },
                             "VARIANT", "VariantName"))
      ->capture_default_str();
  sub->add_flag("--no-figures", opts->no_figures, "Tables only");
  AddVerbosityFlags(sub, opts->quiet);
  sub->footer("Examples:\n"
              "  safelane report mc-lc.json mc-eb.json --out report/        # Monte-Carlo of both families\n"
              "  safelane report results/ --out report-sim/                 # a simulate output\n"
              "  safelane report mc-seed1.json mc-seed1001.json --out r/    # two sweeps of one family, pooled\n"
              "  safelane report nmpc.json --out r-nmpc/                    # NMPC benchmark table\n"
              "  safelane report cv.json lstm.json --out r-pred/            # prediction accuracy per model\n"
              "Results of different commits or configurations are refused (exit 3, naming the files and fields)\n"
              "unless --allow-mixed. Needs /usr/bin/python3 with numpy, scipy, statsmodels, matplotlib.\n"
              "Exit codes: 0 ok, 1 failed, 2 bad command line, 3 bad input file or results that must not be combined.");
  sub->callback([opts, &run] { run = [opts] { return RunReport(*opts); }; });
});

}  // namespace safelane::cli
