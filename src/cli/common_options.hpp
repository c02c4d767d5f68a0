#pragma once
// Options shared by the subcommands (docs/cli.md): --config FILE (a configuration file,
// docs/configuration.md, applied before the other options so that command-line flags override
// it), --quiet / --verbose, the exit-code footer, the progress-display rule (only on a terminal)
// and the provenance block every result file carries.
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include <algorithm>
#include <exception>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "safelane/core/error.hpp"
#include "core/provenance_json.hpp"
#include "safelane/prediction/nn.hpp"
#include "safelane/experiment/comparison.hpp"
#include "experiment/config_json.hpp"

namespace safelane::cli {

/// What --config read, and an error to report once the command runs (an exception must not
/// escape CLI11's parsing: main() maps exceptions to exit codes only around the run).
struct ConfigState {
  std::string path;
  std::exception_ptr error;
  /// Rethrows a deferred error (as InputError, exit code 3).
  void Check() const {
    if (error) std::rethrow_exception(error);
  }
};

/// Adds --config FILE to `sub`. Call it before adding the options that the file may set: CLI11
/// runs option callbacks in the order the options were added, so `apply` (which loads the
/// file's sections into the command's option structs) runs first and the later options'
/// values, when given on the command line, overwrite what the file set.
inline std::shared_ptr<ConfigState> AddConfigOption(CLI::App* sub, std::function<void(const ConfigFile&)> apply,
                                                    const std::string& sections) {
  auto state = std::make_shared<ConfigState>();
  // The sections this command reads: the names before any ':' in `sections` ("train, protocol").
  std::vector<std::string> reads;
  {
    const std::string names = sections.substr(0, sections.find(':'));
    std::size_t b = 0;
    while (b < names.size()) {
      const std::size_t e = std::min(names.find(',', b), names.size());
      std::string n = names.substr(b, e - b);
      n.erase(0, n.find_first_not_of(' '));
      n.erase(n.find_last_not_of(' ') + 1);
      if (!n.empty()) reads.push_back(n);
      b = e + 1;
    }
  }
  sub->add_option_function<std::string>(
      "--config",
      [state, apply, reads, sections](const std::string& path) {
        state->path = path;
        try {
          const ConfigFile f = LoadConfigFile(path);
          // A plain configuration file may hold only sections this command reads: a section it
          // would ignore (e.g. "rai" for simulate) would look applied and silently not be.
          // A result or model file records more than one command reads: taken as it is.
          if (!f.recorded)
            for (const std::string& name : f.SectionNames())
              if (std::find(reads.begin(), reads.end(), name) == reads.end())
                throw InputError(path, 0, "section \"" + name + "\" is not read by this command (it reads " +
                                              sections.substr(0, sections.find(':')) + ")");
          apply(f);
        } catch (...) {
          state->error = std::current_exception();
        }
      },
      "Configuration file (sections " + sections +
          "; `safelane config --defaults all` prints one). A result file that records its configuration "
          "works too. Command-line flags override it.")
      ->type_name("FILE");
  return state;
}

/// --quiet and --verbose (mutually exclusive).
inline void AddVerbosityFlags(CLI::App* sub, bool& quiet, bool* verbose = nullptr) {
  CLI::Option* q = sub->add_flag("--quiet,-q", quiet, "Print nothing on success (errors still go to stderr)");
  if (verbose) sub->add_flag("--verbose,-v", *verbose, "Print more detail (per-step or per-episode lines)")->excludes(q);
}

/// Whether a file can be created in `dir` right now: creates (exclusively) and removes a probe
/// file there. The folder's permission bits are not enough: /proc passes access(W_OK) for root,
/// and a read-only mount or a full quota only shows when a file is made. Empty when it can,
/// else why not.
inline std::string ProbeCreateFileIn(const std::string& dir) {
  const std::string probe = (std::filesystem::path(dir) / (".safelane-probe-" + std::to_string(::getpid()))).string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd < 0) return std::strerror(errno);
  ::close(fd);
  ::unlink(probe.c_str());
  return {};
}

/// Validator for an output file: its folder must exist and a file must be creatable there, and
/// the path must not be a folder, so that a long run does not end in "cannot open for writing"
/// (exit 2 up front, the path in the message).
inline const CLI::Validator kWritableFile(
    [](std::string& path) -> std::string {
      namespace fs = std::filesystem;
      std::error_code ec;
      if (fs::is_directory(path, ec)) return "'" + path + "' is a folder, not a file";
      const fs::path parent = fs::path(path).parent_path();
      const std::string dir = parent.empty() ? std::string(".") : parent.string();
      if (!fs::is_directory(dir, ec)) return "cannot write '" + path + "': no folder '" + dir + "'";
      if (const std::string why = ProbeCreateFileIn(dir); !why.empty())
        return "cannot write '" + path + "': cannot create a file in '" + dir + "' (" + why + ")";
      return {};
    },
    "FILE (in an existing, writable folder)", "WritableFile");

/// Validator for an output folder that the run creates if missing: no part of the path may be
/// a file, and a file must be creatable in the deepest part that exists (where the run's
/// folders will be made).
inline const CLI::Validator kWritableDir(
    [](std::string& path) -> std::string {
      namespace fs = std::filesystem;
      std::error_code ec;
      fs::path existing = fs::path(path);
      while (!existing.empty() && !fs::exists(existing, ec)) existing = existing.parent_path();
      if (existing.empty()) existing = ".";
      if (!fs::is_directory(existing, ec))
        return "cannot make the folder '" + path + "': '" + existing.string() + "' is a file, not a folder";
      if (const std::string why = ProbeCreateFileIn(existing.string()); !why.empty())
        return "cannot write into '" + path + "': cannot create a file in '" + existing.string() + "' (" + why + ")";
      return {};
    },
    "FOLDER (created if missing)", "WritableDir");

/// The help of a --variant option that takes variant specs (safelane/experiment/variants.hpp).
inline std::string VariantOptionHelp() {
  std::string names;
  for (const std::string& n : VariantNames()) names += n + ", ";
  return "Comma list of variants: " + names + "all (the built-ins), or NAME=MODEL_FILE (any model file), e.g. cv,lstm,mine=out/my-lstm.json";
}

/// The check of a --variant option at parse time (exit 2): the comma list's names, without
/// reading any model file (those are read when the run starts: exit 3 naming the file).
inline const CLI::Validator kVariantList(
    [](const std::string& list) {
      try {
        CheckVariantSpecNames(SplitVariantList(list));
      } catch (const InvalidParameter& e) {
        return std::string(e.what()).substr(e.field().size() + 2);
      }
      return std::string();
    },
    "SPEC[,SPEC...]", "VariantList");

/// The footer of every subcommand: its examples, then the exit codes.
inline std::string HelpFooter(const std::string& examples) {
  return "Examples:\n" + examples +
         "\nExit codes: 0 ok, 1 run failed, 2 bad command line, 3 bad input file or value (docs/cli.md).";
}

/// Progress displays go to stderr, and only when it is a terminal and not --quiet.
inline bool ShowProgress(bool quiet) { return !quiet && ::isatty(STDERR_FILENO); }

/// The provenance block of a result file (safelane/core/provenance.hpp), with the LSTM
/// inference build this process uses.
inline nlohmann::json ProvenanceJson() { return ToJson(CurrentProvenance(nn::simd::InferenceKernelDescription())); }

/// A file of the source tree that the program runs (a project Python script): under
/// $SAFELANE_SOURCE_DIR, then the source tree above an in-tree build folder
/// (<src>/<build>/bin/safelane), then under the working directory. Empty when none exists.
inline std::string FindSourceFile(const std::string& relative) {
  namespace fs = std::filesystem;
  std::vector<fs::path> candidates;
  if (const char* s = std::getenv("SAFELANE_SOURCE_DIR"); s && *s) candidates.push_back(fs::path(s) / relative);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) candidates.push_back(exe.parent_path().parent_path().parent_path() / relative);
  candidates.push_back(fs::path(relative));
  for (const fs::path& p : candidates)
    if (fs::is_regular_file(p, ec)) return p.string();
  return "";
}

}  // namespace safelane::cli
