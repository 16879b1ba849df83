#pragma once
// The exit codes of every Vantage process and the one catch ladder at a process's boundary
// (docs/contracts.md, "Exit codes"): a main is `return vantage::run_main("name", [&] { ... });`.

#include <functional>
#include <string_view>

namespace vantage {

inline constexpr int kExitOk = 0;
inline constexpr int kExitError = 1;         ///< an unexpected failure: any other exception (a bug, a failed write)
inline constexpr int kExitConfig = 2;        ///< bad input: a flag, the scene, a config file (the message names it)
inline constexpr int kExitRunFailed = 3;     ///< coordinator: the run was cut short by a failure (a collision, a service lost)
inline constexpr int kExitModelStalled = 4;  ///< coordinator: the run ended, but its model had stopped growing
inline constexpr int kExitDdsStartup = 5;    ///< the DDS participant (its publisher, subscriber, a type or topic) could not start

/// Runs `body` and returns its exit code, or the ladder's: kExitConfig for a ConfigError,
/// kExitDdsStartup for a StartupError, kExitError for any other exception. Each is one line
/// "vantage_<name>: <message>" on stderr (the launcher shows a failed service's log); nothing a
/// process throws reaches std::terminate.
int run_main(std::string_view name, const std::function<int()>& body);

}  // namespace vantage
