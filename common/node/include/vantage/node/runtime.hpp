#pragma once
// The runtime every service process shares (docs/contracts.md, "Service processes"): the flags
// the launcher gives every service, the command-line parse, one catch ladder with the documented
// exit codes, the signal handlers, the participant and the scene's setup. A service is a type
// with its name, its own flags and its body (see serve()); its main.cpp is one line over it.

#include <CLI/CLI.hpp>

#include <concepts>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include "vantage/core/process.hpp"
#include "vantage/dds/participant.hpp"
#include "vantage/scene/scene.hpp"

namespace vantage::node {

/// Exit codes of every Vantage process (vantage/core/process.hpp); vantage_launch passes 3 and 4 of
/// the coordinator on.
inline constexpr int kExitOk = vantage::kExitOk;
inline constexpr int kExitError = vantage::kExitError;
inline constexpr int kExitConfig = vantage::kExitConfig;
inline constexpr int kExitRunFailed = vantage::kExitRunFailed;
inline constexpr int kExitModelStalled = vantage::kExitModelStalled;
inline constexpr int kExitDdsStartup = vantage::kExitDdsStartup;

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

/// Runs a service's body inside the one catch ladder (vantage::run_main) and returns the exit code.
int run(std::string_view name, const std::function<int()>& body);

/// The participant options of a process named `name` on --domain: the one place where the common
/// flags become DDS settings.
dds::ParticipantOptions participant_options(const CommonOptions& common, std::string_view name);

/// Installs the SIGINT/SIGTERM handlers that stop every wait loop cleanly, then joins --domain
/// as participant `name` (QoS profiles as dds::ParticipantOptions resolves them).
dds::Participant join_domain(const CommonOptions& common, std::string_view name);

/// The setup of --scene (robot, sensor, workspace, ROI): all a planner may know of the scene,
/// never its bodies. Throws ConfigError naming the file and the key.
scene::SceneSetup load_setup(const CommonOptions& common);

/// What serve() needs of a service type:
///   static constexpr std::string_view kName;    // "motion": the process is vantage_motion
///   static constexpr std::string_view kAbout;   // the first line of --help
///   static CommonHelp help();                   // what the common flags mean to it
///   void add_flags(CLI::App&);                  // its own flags, bound to its members
///   int run(const CommonOptions&);              // its body: an exit code
template <typename S>
concept Service = requires(S service, CLI::App& app, const CommonOptions& common) {
  { S::kName } -> std::convertible_to<std::string_view>;
  { S::kAbout } -> std::convertible_to<std::string_view>;
  { S::help() } -> std::convertible_to<CommonHelp>;
  service.add_flags(app);
  { service.run(common) } -> std::convertible_to<int>;
};

/// A service process from start to exit code: the common flags and the service's own, the parse,
/// and its body inside the catch ladder. A service's main() is
///   int main(int argc, char** argv) { return vantage::node::serve<vantage::motion_node::Service>(argc, argv); }
template <Service S>
int serve(int argc, char** argv) {
  CLI::App app{std::string(S::kAbout)};
  CommonOptions common;
  S service;
  add_common_options(app, common, S::help());
  service.add_flags(app);
  if (const auto code = parse(app, argc, argv)) return *code;
  return run(S::kName, [&] { return service.run(common); });
}

}  // namespace vantage::node
