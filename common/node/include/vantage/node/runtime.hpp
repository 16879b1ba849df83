#pragma once
// The runtime every service process shares (docs/contracts.md, "Service processes"): the flags
// the launcher gives every service, the command-line parse, and one catch ladder with the
// documented exit codes. A service's main() adds its own flags and runs its body through run().

#include <CLI/CLI.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

namespace vantage::node {

/// Exit codes of every Vantage process; vantage_launch passes 3 and 4 of the coordinator on.
inline constexpr int kExitOk = 0;
inline constexpr int kExitError = 1;         ///< an unexpected failure (a DDS participant that cannot start, a bug)
inline constexpr int kExitConfig = 2;        ///< bad input: a flag, the scene, a config file (the message names it)
inline constexpr int kExitRunFailed = 3;     ///< the run was cut short by a failure (a collision, a service lost)
inline constexpr int kExitModelStalled = 4;  ///< the run ended, but its model had stopped growing

/// The flags the launcher gives every service, one type each.
struct CommonOptions {
  std::string scene;                   ///< --scene: a name (config/scenes/<name>.yaml) or a file
  std::filesystem::path out;           ///< --out: the run's output folder
  int domain = -1;                     ///< --domain: DDS domain id (-1: the profiles' default)
  std::string run_id;                  ///< --run-id: one id shared by every process and host of a run (empty: none given)
  std::optional<std::uint64_t> seed;   ///< --seed (each service says what it seeds; unset: its default)
  bool deterministic = false;          ///< --deterministic (docs/deterministic.md)
  /// --security-dir: this process's DDS Security identity folder (docs/security.md); empty: plain
  /// DDS. Given, it is put in $VANTAGE_DDS_SECURITY_DIR, where every dds::Participant of the
  /// process takes it from, so a service's own code needs nothing for it.
  std::filesystem::path security_dir;
};

/// What the common flags mean to one service (help texts; empty: a generic text).
struct CommonHelp {
  std::string scene;
  std::string out;
  std::string seed;
  std::string deterministic;
  bool scene_required = true;
};

/// Adds --scene, --out, --domain, --run-id, --seed, --deterministic and --security-dir to `app`,
/// bound to `options`.
void add_common_options(CLI::App& app, CommonOptions& options, const CommonHelp& help = {});

/// Parses the command line. nullopt: go on; else the code to exit with (0 after --help, 2 for a
/// bad or unknown flag, with CLI11's message on stderr).
std::optional<int> parse(CLI::App& app, int argc, char** argv);

/// Runs a service's body inside the one catch ladder and returns the exit code: what `body`
/// returns; kExitConfig for a ConfigError; kExitError for any other exception. Each failure is
/// one line "vantage_<name>: <message>" on stderr (the launcher shows a failed service's log).
int run(std::string_view name, const std::function<int()>& body);

}  // namespace vantage::node
