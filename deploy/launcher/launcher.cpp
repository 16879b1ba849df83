// vantage_launch: starts every Vantage service as its own process on this machine, runs one
// modelling run to its end, stops everything cleanly, and writes the report. The recorder
// (vantage_record) starts first and stops last, so runs/<x>/run.mcap holds all the run's traffic.
//
// The services are the same binaries a multi-host deployment starts by hand or from unit files
// (deploy/systemd/); --only and --skip select which run here.
//
// It is the front door: everything it is given (flags, the scene with its meshes and arm, the arm's
// start, the output folder, the DDS domain) is checked before any process starts, and a bad input
// ends with its message on the terminal and exit code 2 (front_door.hpp). Exit codes: 0 done, 1 the
// run finished with problems, 2 refused (nothing was started) or stopped because another run
// publishes on its DDS domain, 4 the model had stopped growing, 130 stopped by a signal.

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cctype>
#include <charconv>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "front_door.hpp"
#include "host_plan.hpp"
#include "vantage/config/yaml.hpp"
#include "vantage/core/process.hpp"
#include "vantage/core/view_method.hpp"
#include "vantage/dds/participant.hpp"
#include "vantage/dds/security.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

std::atomic<int> g_signal{0};
// The coordinator's exit code for a run that ended while its model had stopped growing
// (services/coordinator/README.md); the launcher passes it on.
constexpr int kExitModelStalled = 4;
void on_signal(int signal) { g_signal = signal; }

struct Child {
  Child() = default;
  Child(std::string name_, pid_t pid_, std::vector<std::string> args_ = {})
      : name(std::move(name_)), pid(pid_), args(std::move(args_)) {}
  std::string name;
  pid_t pid = -1;
  bool exited = false;
  int exit_code = -1;
  bool signalled_by_us = false;
  std::vector<std::string> args;  // to start it again (supervised services)
  int restarts = 0;
  Clock::time_point restart_at{};  // when a supervised service that died is started again
};

// Services the launcher starts again when they die (supervision), and how often. Only those whose
// restart loses nothing the run needs (docs/contracts.md, "What a restart loses"): sensor_sim holds
// no state (the arm's joints are durable on DDS); mapping replays <out>/map.journal (every scan it
// integrated); registration reloads <out>/model/checkpoint.bin, written after every fused scan;
// motion rebuilds its replica from the durable map snapshot and deltas, and its roadmap from that;
// nbv takes the scans of <out>/nbv.journal in again for its targets, and is sent the whole model;
// arm_sim starts where <out>/arm.state says the arm stopped, and answers the trajectory it was
// executing as interrupted. A request in flight when one of them died is sent again by the
// coordinator after its timeout (a scan is taken again). The coordinator is started again with
// --continue: it goes on from the iterations of <out>/run.json once the arm is at rest.
constexpr const char* kSupervised[] = {"sensor_sim", "mapping", "registration", "motion", "nbv", "arm_sim", "coordinator"};
constexpr int kMaxRestarts = 5;
bool supervised(const std::string& name) {
  return std::find(std::begin(kSupervised), std::end(kSupervised), name) != std::end(kSupervised);
}
// A crash (a signal, an unexpected failure: exit 1) is restarted; a refused configuration (2), a
// run that ended (3, 4) or a DDS participant that cannot start on this machine (5) is not:
// starting again cannot help (the systemd unit's RestartPreventExitStatus says the same). Nor is a
// coordinator that exited 0: its run is over.
bool restartable(const std::string& name, int exit_code) {
  return exit_code != vantage::kExitConfig && exit_code != vantage::kExitRunFailed &&
         exit_code != vantage::kExitModelStalled && exit_code != vantage::kExitDdsStartup &&
         !(name == "coordinator" && exit_code == vantage::kExitOk);
}
// The DDS profile of a service started again. On one host (vantage.local: shared memory, UDP as
// well) it talks UDP only: with Fast DDS 2.9.1 a process killed with -9 leaves its shared-memory
// port behind, and the new process that opens it as a zombie's removes a segment the others still
// write to (eProsima/Fast-DDS#4728, fixed after 2.9; #5469): a coordinator started again so found
// neither registration nor the arm in 30 s. A shared-memory-only profile stays as it is (the others
// have no UDP to meet it on).
std::string restart_profile() {
  const char* profile = std::getenv("VANTAGE_DDS_PARTICIPANT");
  const std::string current = profile != nullptr && *profile != '\0' ? profile : "vantage.local";
  return current == "vantage.local" ? "vantage.udp" : current;
}
// 1 s, 2 s, 4 s, 8 s, 8 s: a service that dies at once again is not restarted in a tight loop.
std::chrono::milliseconds restart_delay(int restarts) {
  return std::chrono::milliseconds(1000 << std::min(restarts, 3));
}

fs::path executable_dir() { return fs::canonical("/proc/self/exe").parent_path(); }

// Starts `args` with stdout+stderr to `log` (the coordinator's stdout stays on the terminal: its
// iteration lines are the run's progress).
// `profile`, when given, is the child's VANTAGE_DDS_PARTICIPANT.
pid_t spawn(const std::vector<std::string>& args, const fs::path& log, bool keep_stdout, bool append = false,
            const std::string& profile = "") {
  // Everything the child needs is made before fork(): DDS threads run in this process, and after a
  // fork only async-signal-safe calls are safe until exec.
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const std::string profile_entry = "VANTAGE_DDS_PARTICIPANT=" + profile;
  std::vector<char*> envp;
  for (char** e = environ; *e != nullptr; ++e)
    if (profile.empty() || std::strncmp(*e, "VANTAGE_DDS_PARTICIPANT=", 24) != 0) envp.push_back(*e);
  if (!profile.empty()) envp.push_back(const_cast<char*>(profile_entry.c_str()));
  envp.push_back(nullptr);
  const std::string log_file = log.string();
  const pid_t launcher = getpid();
  const pid_t pid = fork();
  if (pid != 0) return pid;
  setpgid(0, 0);  // own process group: the terminal's Ctrl-C reaches only the launcher, which relays it
  // Until execv the child runs the launcher's handlers: a SIGTERM caught here (the launcher killed
  // at this moment) would set the launcher's flag and be lost, and the service would run on
  // orphaned (1 in 6 runs of FrontDoor.ServicesDieWithTheirLauncher). The default action ends it.
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  // A service outlives no launcher, however it ends (even SIGKILL): SIGTERM stops it cleanly.
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (getppid() != launcher) _exit(1);  // the launcher died before prctl took effect
  const int fd = open(log_file.c_str(), O_WRONLY | O_CREAT | (append ? O_APPEND : O_TRUNC), 0644);
  if (fd >= 0) {
    if (!keep_stdout) dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    close(fd);
  }
  execve(argv[0], argv.data(), envp.data());
  std::fprintf(stderr, "vantage_launch: cannot execute %s: %s\n", argv[0], std::strerror(errno));
  _exit(127);
}

// Why a process failed, where the user looks first: its name, what happened, and the end of its log.
void report_failure(const std::string& what, const fs::path& log) {
  const auto lines = vantage::launch::tail(log, 20);
  if (lines.empty()) {
    std::fprintf(stderr, "vantage_launch: %s (its log %s is empty)\n", what.c_str(), log.c_str());
    return;
  }
  std::fprintf(stderr, "vantage_launch: %s; the end of %s:\n", what.c_str(), log.c_str());
  for (const auto& line : lines) std::fprintf(stderr, "  | %s\n", line.c_str());
}

// Another run on our DDS domain: its services stamp their status with their own run id. Samples
// without one are services still starting (the status publisher's first word), ours included.
// It also sees our run's coordinator stop, which ends the run on a host that does not run it.
class ForeignRunWatch {
 public:
  ForeignRunWatch(int domain, std::string run_id, const fs::path& identity)
      : participant_(vantage::dds::ParticipantOptions().with_name("vantage_launch").with_domain(domain).with_security_dir(
            identity.string())),
        status_(participant_.reader(vantage::dds::topics::kStatus)),
        run_id_(std::move(run_id)) {}

  /// "its <service> (run <id>)" for the first foreign status seen, else nothing.
  std::optional<std::string> foreign() {
    while (auto s = status_.take()) {
      const std::string id = s->header().run_id().to_string();
      if (!id.empty() && id != run_id_) return fmt::format("its {} (run {})", s->service().to_string(), id);
      if (id == run_id_ && s->service().to_string() == "coordinator" && s->state() == vantage::msg::kStateStopping)
        coordinator_stopped_ = true;
    }
    return std::nullopt;
  }
  /// Our run's coordinator (wherever it runs) has published its final status: the run is over.
  bool coordinator_stopped() const { return coordinator_stopped_; }

 private:
  vantage::dds::Participant participant_;
  vantage::dds::Reader<vantage::msg::ServiceStatus> status_;
  std::string run_id_;
  bool coordinator_stopped_ = false;
};

// The executable `name` on $PATH, or empty.
fs::path find_on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string dirs = path != nullptr ? path : "/usr/bin:/bin";
  for (std::size_t start = 0; start <= dirs.size();) {
    const std::size_t end = std::min(dirs.find(':', start), dirs.size());
    const fs::path candidate = fs::path(dirs.substr(start, end - start)) / name;
    if (end > start && ::access(candidate.c_str(), X_OK) == 0) return candidate;
    start = end + 1;
  }
  return {};
}

void reap(std::vector<Child>& children) {
  for (auto& c : children) {
    if (c.exited || c.pid <= 0) continue;
    int status = 0;
    if (waitpid(c.pid, &status, WNOHANG) == c.pid) {
      c.exited = true;
      c.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
  }
}

bool all_exited(const std::vector<Child>& children) {
  for (const auto& c : children) {
    if (!c.exited) return false;
  }
  return true;
}

// SIGINT to every live child, then up to `grace` for them to exit, then SIGKILL.
void stop_all(std::vector<Child>& children, std::chrono::milliseconds grace) {
  for (auto& c : children) {
    if (!c.exited) {
      c.signalled_by_us = true;
      kill(c.pid, SIGINT);
    }
  }
  const auto deadline = Clock::now() + grace;
  while (Clock::now() < deadline) {
    reap(children);
    if (all_exited(children)) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (auto& c : children) {
    if (!c.exited) {
      std::fprintf(stderr, "vantage_launch: %s did not stop within %.1f s: killing it\n", c.name.c_str(),
                   grace.count() / 1000.0);
      kill(c.pid, SIGKILL);
      int status = 0;
      waitpid(c.pid, &status, 0);
      c.exited = true;
      c.exit_code = 128 + SIGKILL;
    }
  }
}

// The identity folders of a secure run (docs/security.md): `dir`'s, made by make_identities.sh
// (a new CA and every identity) when they are not all there and `dir` may be written: the default
// folder, a new or empty one, or one that holds its CA. A folder of identities without the CA's key
// (made elsewhere and copied) must hold every one needed, and so must any folder on several hosts
// (`may_make` false): a CA made on one host would be trusted by none of the others.
void prepare_identities(const fs::path& dir, const std::vector<std::string>& identities, const fs::path& bin,
                        const fs::path& log, bool may_make) {
  std::vector<std::string> missing;
  for (const auto& id : identities) {
    if (vantage::dds::security::find_grant(id) == nullptr)
      throw vantage::ConfigError(fmt::format("no DDS Security identity is defined for {} (common/dds/src/security.cpp)", id));
    if (!fs::exists(dir / id / "permissions.p7s")) missing.push_back(id);
  }
  if (!missing.empty() && !may_make) {
    throw vantage::ConfigError(fmt::format("--security-dir {}: no identity folder for {}: on several hosts the identities "
                                           "are made once (deploy/security/make_identities.sh {}) and copied to every "
                                           "host", dir.string(), fmt::join(missing, ", "), dir.string()));
  }
  if (!missing.empty()) {
    std::error_code ec;
    const bool writable = !fs::exists(dir) || fs::is_empty(dir, ec) || fs::exists(dir / "ca" / "ca.key");
    if (!writable) {
      throw vantage::ConfigError(fmt::format("--security-dir {}: no identity folder for {} and no CA key to make one "
                                             "(make them with deploy/security/make_identities.sh {}, or give a new folder)",
                                             dir.string(), fmt::join(missing, ", "), dir.string()));
    }
    const fs::path script = vantage::config::resolve("deploy/security/make_identities.sh");
    const std::string command = fmt::format("'{}' '{}' --bin '{}' > '{}' 2>&1", script.string(), dir.string(),
                                            bin.string(), log.string());
    if (std::system(command.c_str()) != 0) {
      throw vantage::ConfigError(fmt::format("cannot make the DDS Security identities in {}: {} failed ({})",
                                             dir.string(), script.string(), log.string()));
    }
  }
  for (const auto& id : identities) vantage::dds::security::identity_files(dir / id);  // throws naming the file
}

std::string timestamp() {
  const std::time_t now = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&now));
  return buf;
}

}  // namespace

namespace {

int run_tool(int argc, char** argv) {
  CLI::App app{"Vantage: autonomous 3D object modelling. Checks the scene and the options, starts every service as a "
               "process, runs one modelling run on the scene, stops everything and writes the report."};
  std::string scene = "bunny";
  std::string out;
  std::string method = "paper";
  int max_views = 0;
  int domain = -1;
  unsigned seed = 1;
  std::vector<std::string> only, skip;
  bool no_report = false;
  bool no_record = false;
  bool no_foxglove = false;
  bool resume = false;
  bool deterministic = false;
  std::vector<std::string> services = {"arm_sim", "sensor_sim", "mapping", "registration", "nbv", "motion"};
  std::vector<std::string> selectable = services;
  selectable.insert(selectable.end(), {"coordinator", "recorder", "scip", "scip_emulator"});
  // The range sensor: the simulator, or the SCIP 2.0 driver (services/scip) with its device
  // emulator in simulation, or a real device at --sensor-address with --no-sensor-emulator.
  std::string sensor = "sim", sensor_address, sensor_model = "urg-04lx";
  int sweep_lines = 256;
  bool no_sensor_emulator = false;
  app.add_option("--sensor", sensor, "range sensor: sim (vantage_sensor_sim) or scip (vantage_scip, a Hokuyo on SCIP 2.0)")
      ->check(CLI::IsMember({"sim", "scip"}))
      ->capture_default_str();
  app.add_option("--sensor-address", sensor_address,
                 "scip: tcp://HOST:PORT or serial:///dev/ttyACM0 (default tcp://127.0.0.1:10940); in simulation the "
                 "emulator serves it (loopback TCP, or 'pty' for a pseudo-terminal)");
  app.add_option("--sensor-model", sensor_model, "scip in simulation: the emulated device, urg-04lx or ust-10lx")
      ->check(CLI::IsMember({"urg-04lx", "ust-10lx"}))
      ->capture_default_str();
  app.add_option("--sweep-lines", sweep_lines, "scip: lines per sweep (joint 6 turns half a turn over them)")
      ->check(CLI::Range(16, 4096))
      ->capture_default_str();
  app.add_flag("--no-sensor-emulator", no_sensor_emulator, "scip: a real device answers at --sensor-address");
  app.add_option("--scene", scene, "scene name (config/scenes/<name>.yaml) or a scene file")->capture_default_str();
  app.add_option("--out", out, "output folder (default: runs/<scene>-<time>); must be new or empty unless --resume");
  app.add_flag("--resume", resume,
               "continue the model of the earlier run in --out (same scene): registration reloads its "
               "model/checkpoint.bin; the map, the roadmap and run.json start afresh, the other files are replaced");
  app.add_option("--method", method, "view planner: paper, volumetric or random")
      ->check(CLI::Validator(vantage::view_method_problem, "METHOD"))
      ->capture_default_str();
  app.add_option("--max-views", max_views, "view budget (0: the coordinator's default, 150)")->check(CLI::Range(0, 100000));
  std::optional<double> compute_budget;
  app.add_option("--compute-budget", compute_budget,
                 "planning compute per iteration shared out among the motion requests, s (0: no limit; default 1)")
      ->check(CLI::Range(0.0, 60.0));
  // Fast DDS's UDP ports are 7400 + 250 x domain + ...: past 232 they leave the 16-bit port range.
  app.add_option("--domain", domain, "DDS domain id, 0..232 (default: one in 20..232 no other run or test on this host holds)")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            long id = 0;
            const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), id);
            if (ec != std::errc() || end != v.data() + v.size()) return "not a whole number: " + v;
            return id >= 0 && id <= 232 ? std::string()
                                        : fmt::format("DDS domain {} is outside 0..232 (Fast DDS's UDP ports, "
                                                      "7400 + 250 x domain, would pass 65535)", id);
          },
          "0..232"));
  app.add_option("--seed", seed, "seed for noise and sampling")->capture_default_str();
  std::string run_id_arg;
  app.add_option("--run-id", run_id_arg,
                 "run id in every message (default: <scene>-<time>); services started by hand on other hosts for "
                 "this run take the same one, any other is another run's")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            // It also names the default run folder, runs/<run id>.
            return vantage::launch::run_id_problem(v);
          },
          "ID"));
  app.add_option("--only", only, "start only these services (others run elsewhere; recorder is one of them)")
      ->check(CLI::IsMember(selectable));
  app.add_option("--skip", skip, "do not start these services (they run elsewhere; recorder is one of them)")
      ->check(CLI::IsMember(selectable));
  bool secure = false;
  std::string security_dir_arg;
  app.add_flag("--secure", secure,
               "DDS Security: every process authenticated by its own certificate, allowed only its own topics, all "
               "traffic encrypted (docs/security.md); identities made in <out>/security unless --security-dir");
  app.add_option("--security-dir", security_dir_arg,
                 "with --secure: the identity folders (deploy/security/make_identities.sh DIR); made there when "
                 "new or empty, reused otherwise; with --host-plan required, made once and copied to every host");
  std::string host_plan_arg, host_name;
  app.add_option("--host-plan", host_plan_arg,
                 "several hosts: the plan of which services run where (config/hosts/<name>.yaml or a file); with --host, "
                 "starts that host's services only, on the plan's DDS domain, with its discovery server (deploy/README.md); "
                 "with --secure, discovery by unicast to the plan's addresses instead (docs/security.md)");
  app.add_option("--host", host_name, "this host's name in --host-plan");
  bool print_env = false;
  app.add_flag("--print-env", print_env,
               "with --host-plan and --host: print that host's /etc/vantage/host.env for the systemd units "
               "(deploy/systemd/) and exit");
  app.add_flag("--no-report", no_report, "skip the ground-truth evaluation and report");
  app.add_flag("--no-record", no_record, "do not record the run's DDS traffic (run.mcap)");
  app.add_flag("--no-foxglove", no_foxglove,
               "leave run.mcap with the raw topics only (no foxglove/ 3D channels added after the run)");
  app.add_flag("--deterministic", deterministic,
               "every time budget buys a fixed amount of work instead: one seed gives one run, view for view, on any "
               "machine, loaded or not (passed to every service; docs/deterministic.md)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help is a "parse error" that exits 0; every real one is a bad input: exit 2, like the checks below.
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "vantage_launch: %s (--help lists the options)\n", e.what());
    return 2;
  }

  std::optional<vantage::launch::HostPlan> plan;
  const vantage::launch::HostPlan::Host* here = nullptr;  // this host, with a plan
  if (sensor == "scip") {
    if (sensor_address.empty()) sensor_address = "tcp://127.0.0.1:10940";
    std::replace(services.begin(), services.end(), std::string("sensor_sim"), std::string("scip"));
    if (!no_sensor_emulator) services.insert(services.begin() + 1, "scip_emulator");
  } else if (!sensor_address.empty() || no_sensor_emulator) {
    std::fprintf(stderr, "vantage_launch: --sensor-address and --no-sensor-emulator need --sensor scip\n");
    return 2;
  }
  // In simulation the emulator serves the address: loopback TCP at its port, or a new pty.
  int emulator_port = -1;
  if (sensor == "scip" && !no_sensor_emulator && sensor_address != "pty") {
    const std::string prefix = "tcp://127.0.0.1:";
    if (!sensor_address.starts_with(prefix) || sensor_address.size() == prefix.size() ||
        !std::all_of(sensor_address.begin() + static_cast<std::ptrdiff_t>(prefix.size()), sensor_address.end(), ::isdigit)) {
      std::fprintf(stderr, "vantage_launch: --sensor-address %s: the emulator serves tcp://127.0.0.1:PORT or pty "
                   "(a real device: --no-sensor-emulator)\n", sensor_address.c_str());
      return 2;
    }
    emulator_port = std::stoi(sensor_address.substr(prefix.size()));
    if (emulator_port < 1 || emulator_port > 65535) {
      std::fprintf(stderr, "vantage_launch: --sensor-address %s: port outside 1..65535\n", sensor_address.c_str());
      return 2;
    }
  } else if (sensor == "scip" && no_sensor_emulator && sensor_address == "pty") {
    std::fprintf(stderr, "vantage_launch: --sensor-address pty is the emulator's; a real device has a tcp:// or serial:// address\n");
    return 2;
  }

  const auto selected = [&](const std::string& s) {
    if (here != nullptr) return here->runs(s);
    if (!only.empty() && std::find(only.begin(), only.end(), s) == only.end()) return false;
    return std::find(skip.begin(), skip.end(), s) == skip.end();
  };
  const fs::path bin = executable_dir();

  // The front door: every check before anything is started or written.
  fs::path scene_file, out_dir, discovery_server, security_dir;
  std::string scene_name, run_id;
  std::optional<ForeignRunWatch> watch;
  try {
    if (print_env && host_plan_arg.empty()) throw vantage::ConfigError("--print-env: give --host-plan and --host");
    if (print_env && secure)
      throw vantage::ConfigError("--print-env with --secure: the systemd units (deploy/systemd/) run plain DDS; secure "
                                 "mode on several hosts is vantage_launch --secure --host-plan on each host");
    if (!security_dir_arg.empty() && !secure) throw vantage::ConfigError("--security-dir: give --secure with it");
    // One CA for every host: identities made here would be this host's own CA, which the others refuse.
    if (secure && !host_plan_arg.empty() && security_dir_arg.empty())
      throw vantage::ConfigError("--secure with --host-plan: give --security-dir, the identities made once with "
                                 "deploy/security/make_identities.sh and copied to every host (docs/security.md, "
                                 "\"Several hosts\")");
    if (host_plan_arg.empty() != host_name.empty())
      throw vantage::ConfigError(host_name.empty() ? "--host-plan: give this host's name in it too (--host NAME)"
                                                   : "--host: give the host plan it names (--host-plan FILE)");
    if (!host_plan_arg.empty()) {
      if (!only.empty() || !skip.empty())
        throw vantage::ConfigError("--only/--skip: the host plan says which services run on this host; leave them out");
      if (domain >= 0)
        throw vantage::ConfigError("--domain: the host plan gives the DDS domain (domain:), the same on every host; leave it out");
      plan = vantage::launch::load_host_plan(vantage::launch::find_host_plan(host_plan_arg));
      here = &plan->host(host_name);
      if (print_env) {
        std::string list;
        for (const auto& s : here->services) list += (list.empty() ? "" : " ") + s;
        std::printf("# host.env of host %s in %s (vantage_launch --print-env), for deploy/systemd/\n"
                    "VANTAGE_HOST=%s\nVANTAGE_ADDRESS=%s\nVANTAGE_SERVICES=\"%s\"\nVANTAGE_DDS_DOMAIN=%d\n"
                    "VANTAGE_DDS_PARTICIPANT=%s\nROS_DISCOVERY_SERVER=%s\n",
                    here->name.c_str(), plan->file.c_str(), here->name.c_str(), here->address.c_str(), list.c_str(),
                    plan->domain, plan->participant_profile.c_str(), plan->discovery_locator().c_str());
        if (plan->discovery_host == here->name)
          std::printf("VANTAGE_DISCOVERY_ADDRESS=%s\nVANTAGE_DISCOVERY_PORT=%d\n", here->address.c_str(),
                      plan->discovery_port);
        std::printf("VANTAGE_ROOT=%s\nVANTAGE_DDS_PROFILES=%s\nVANTAGE_BIN=%s\nVANTAGE_RUNS=/var/lib/vantage/runs\n",
                    vantage::config::source_root().c_str(),
                    (vantage::config::source_root() / "config" / "dds" / "profiles.xml").c_str(), bin.c_str());
        return 0;
      }
      // A plan's host that is not this machine would start the wrong services, or announce an
      // address nobody can reach.
      const auto local = vantage::launch::local_ipv4_addresses();
      if (std::find(local.begin(), local.end(), here->address) == local.end())
        throw vantage::ConfigError(fmt::format("--host {}: its address {} ({}) is not one of this machine's ({}): is this "
                                               "host {}?",
                                               host_name, here->address, plan->file.string(), fmt::join(local, ", "),
                                               host_name));
      if (run_id_arg.empty()) run_id_arg = plan->run_id;
      if (run_id_arg.empty())
        throw vantage::ConfigError(fmt::format("--run-id: give the run id, the same on every host of {} (or run_id: in "
                                               "the plan): each host's services must stamp one run's id",
                                               plan->file.string()));
      domain = plan->domain;
      // Every process of this host (this one included): UDP only (shared memory would not reach
      // the other hosts), and no multicast. (Restricting the participants to the plan's address with
      // Fast DDS 2.9.1's interface whitelist stopped discovery through the server altogether, checked
      // here; they announce every interface.)
      setenv("VANTAGE_DDS_PARTICIPANT", plan->participant_profile.c_str(), 1);
      if (secure) {
        // Checked with Fast DDS 2.9.1 (docs/security.md): behind a discovery server secure participants
        // never match (authentication replaces the server's well-known GUID prefix, by which its clients
        // know it) and, with RTPS protection, abort on an assertion in SecurityManager::encode_rtps_message.
        // So secure discovery is SIMPLE, by unicast to every host of the plan (participant.cpp).
        std::string peers;
        for (const auto& h : plan->hosts) peers += (peers.empty() ? "" : ",") + h.address;
        setenv("VANTAGE_DDS_PEERS", peers.c_str(), 1);
        setenv("VANTAGE_DDS_ADDRESS", here->address.c_str(), 1);
        unsetenv("ROS_DISCOVERY_SERVER");
      } else {
        if (plan->discovery_host == here->name) {
          discovery_server = find_on_path("fast-discovery-server");
          if (discovery_server.empty())
            throw vantage::ConfigError("this host runs the plan's discovery server, but fast-discovery-server is not "
                                       "installed (Debian package fastdds-tools)");
        }
        setenv("ROS_DISCOVERY_SERVER", plan->discovery_locator().c_str(), 1);
      }
    }
    scene_file = vantage::launch::find_scene(scene);
    scene_name = vantage::launch::check_scene(scene_file);
    run_id = run_id_arg.empty() ? fmt::format("{}-{}", scene_file.stem().string(), timestamp()) : run_id_arg;
    std::vector<std::pair<std::string, std::string>> needed;  // what is started here, and the flag that leaves it out
    for (const auto& s : services)
      if (selected(s)) needed.emplace_back("vantage_" + s, "--skip " + s);
    if (selected("coordinator")) needed.emplace_back("vantage_coordinator", "--skip coordinator");
    if (!no_record && selected("recorder")) needed.emplace_back("vantage_record", "--no-record");
    if (!no_record && selected("recorder") && !no_foxglove) needed.emplace_back("vantage_mcap", "--no-foxglove");
    if (!no_report && selected("coordinator")) needed.emplace_back("vantage_report", "--no-report");
    for (const auto& [exe, without] : needed) {
      if (!fs::exists(bin / exe))
        throw vantage::ConfigError(fmt::format("{} is not built ({}); build it, or run without it ({})", exe,
                                               (bin / exe).string(), without));
    }
    out_dir = vantage::launch::choose_out(out, resume, scene_name, run_id);
    domain = vantage::launch::choose_domain(domain);
    if (!secure) watch.emplace(domain, run_id, fs::path());  // throws on a bad DDS profile, which every service would fail on alike
    vantage::launch::create_out(out_dir);
    if (secure) {
      security_dir = fs::absolute(security_dir_arg.empty() ? out_dir / "security" : fs::path(security_dir_arg));
      std::vector<std::string> identities = {"launcher"};
      for (const auto& s : services)
        if (selected(s)) identities.push_back(s);
      if (selected("coordinator")) identities.push_back("coordinator");
      if (!no_record && selected("recorder")) identities.push_back("recorder");
      try {
        prepare_identities(security_dir, identities, bin, out_dir / "logs" / "make_identities.log", !plan);
        watch.emplace(domain, run_id, security_dir / "launcher");
      } catch (const vantage::ConfigError&) {
        // Refused: leave no half-made run folder behind (a resumed run's folder is the earlier run's).
        if (!resume) fs::remove_all(out_dir);
        throw;
      }
    }
  } catch (const vantage::ConfigError& e) {
    std::fprintf(stderr, "vantage_launch: %s\n", e.what());
    return 2;
  }

  std::vector<std::string> common = {"--scene", scene_file.string(), "--out", out_dir.string(), "--domain",
                                     std::to_string(domain), "--run-id", run_id, "--seed", std::to_string(seed)};
  if (deterministic) common.push_back("--deterministic");
  // Secure: each process its own identity, nothing else (docs/security.md).
  const auto with_identity = [&](std::vector<std::string>& args, const std::string& identity) {
    if (!security_dir.empty()) args.insert(args.end(), {"--security-dir", (security_dir / identity).string()});
  };

  // Registration's OpenMP threads must not spin-wait: on 2 cores they would starve every other process.
  setenv("OMP_WAIT_POLICY", "passive", 0);
  // Deterministic mode: OpenMP teams of exactly the threads asked for (a smaller team would split
  // registration's sums differently).
  if (deterministic) setenv("OMP_DYNAMIC", "false", 1);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::printf("vantage: scene %s, method %s, run %s, DDS domain %d%s%s\n  output: %s\n", scene_name.c_str(),
              method.c_str(), run_id.c_str(), domain, resume ? ", resuming its model" : "",
              deterministic ? ", deterministic" : "", out_dir.c_str());
  if (!security_dir.empty())
    std::printf("  DDS Security: authenticated, access-controlled, encrypted; identities in %s\n", security_dir.c_str());
  if (here != nullptr) {
    std::string list;
    for (const auto& s : here->services) list += (list.empty() ? "" : ", ") + s;
    const std::string discovery = !security_dir.empty()
                                      ? fmt::format("discovery by unicast to {}", std::getenv("VANTAGE_DDS_PEERS"))
                                      : fmt::format("discovery server {}{}", plan->discovery_locator(),
                                                    discovery_server.empty() ? "" : " (started here)");
    std::printf("  host %s (%s) of %s: %s; %s\n", here->name.c_str(), here->address.c_str(), plan->file.c_str(),
                list.c_str(), discovery.c_str());
  }
  std::fflush(stdout);

  // The plan's discovery server first: every participant of the run, on every host, finds the
  // others through it. It is stopped last.
  std::optional<Child> discovery;
  if (!discovery_server.empty()) {
    const std::vector<std::string> args = {discovery_server.string(), "-i", "0", "-l", here->address, "-p",
                                           std::to_string(plan->discovery_port)};
    discovery = Child{"discovery_server", spawn(args, out_dir / "logs" / "discovery_server.log", false)};
  }

  std::optional<std::string> foreign;
  const auto foreign_run_seen = [&] {
    if (!foreign) foreign = watch->foreign();
    return foreign.has_value();
  };

  // The recorder first, so that it misses nothing: once its readers exist (its ready file), every
  // writer that appears later is matched by discovery before the coordinator sends its first request.
  std::optional<Child> recorder;
  if (!no_record && selected("recorder")) {
    const fs::path ready = out_dir / "logs" / "recorder.ready";
    fs::remove(ready);
    std::vector<std::string> args = {(bin / "vantage_record").string()};
    args.insert(args.end(), common.begin(), common.end());
    with_identity(args, "recorder");
    args.insert(args.end(), {"--method", method, "--ready-file", ready.string()});
    recorder = Child{"recorder", spawn(args, out_dir / "logs" / "recorder.log", false)};
    const auto deadline = Clock::now() + std::chrono::seconds(10);
    std::vector<Child> just_recorder = {*recorder};
    while (!fs::exists(ready) && Clock::now() < deadline && g_signal == 0 && !foreign_run_seen()) {
      reap(just_recorder);
      if (just_recorder[0].exited) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    *recorder = just_recorder[0];
    if (recorder->exited) {
      report_failure(fmt::format("the recorder exited at start-up with code {}: this run is not recorded", recorder->exit_code),
                     out_dir / "logs" / "recorder.log");
    } else if (!fs::exists(ready) && !foreign) {
      std::fprintf(stderr, "vantage_launch: the recorder is not ready after 10 s: starting the run anyway\n");
    }
    fs::remove(ready);
  }

  std::vector<Child> children;
  if (!foreign) {
    for (const auto& s : services) {
      if (!selected(s)) continue;
      std::vector<std::string> args = {(bin / ("vantage_" + s)).string()};
      args.insert(args.end(), common.begin(), common.end());
      with_identity(args, s);
      if (s == "scip_emulator") {
        args.insert(args.end(), {"--model", sensor_model});
        if (emulator_port > 0) {
          args.insert(args.end(), {"--port", std::to_string(emulator_port)});
        } else {
          // The pty's path is known once the emulator made it: the driver is given that path.
          const fs::path endpoint = out_dir / "logs" / "scip_emulator.endpoint";
          fs::remove(endpoint);
          args.insert(args.end(), {"--pty", "--endpoint-file", endpoint.string()});
          children.push_back({s, spawn(args, out_dir / "logs" / (s + ".log"), false), args});
          const auto deadline = Clock::now() + std::chrono::seconds(10);
          while (!fs::exists(endpoint) && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(20));
          std::ifstream in(endpoint);
          std::getline(in, sensor_address);
          if (sensor_address.empty()) sensor_address = "serial:///dev/null";  // the driver then names the failure
          continue;
        }
      }
      if (s == "scip") args.insert(args.end(), {"--sensor-address", sensor_address, "--lines", std::to_string(sweep_lines)});
      if (s == "motion" && sensor == "scip") args.push_back("--swept-sensor");
      children.push_back({s, spawn(args, out_dir / "logs" / (s + ".log"), false), args});
    }
  }

  std::optional<std::size_t> coordinator;
  if (selected("coordinator") && !foreign) {
    std::vector<std::string> args = {(bin / "vantage_coordinator").string()};
    args.insert(args.end(), common.begin(), common.end());
    with_identity(args, "coordinator");
    args.insert(args.end(), {"--method", method});
    if (max_views > 0) args.insert(args.end(), {"--max-views", std::to_string(max_views)});
    if (compute_budget) args.insert(args.end(), {"--compute-budget", fmt::format("{}", *compute_budget)});
    if (sensor == "scip") {
      // A sweep takes lines x the line period (URG-04LX: 10 lines/s, the slowest) plus the turn's check.
      args.insert(args.end(), {"--scan-timeout", fmt::format("{:.0f}", sweep_lines * 0.1 + 30.0),
                               "--sensor-name", fmt::format("SCIP 2.0 {} at {}", no_sensor_emulator ? std::string("device") :
                                                            sensor_model + " (emulated)", sensor_address)});
    }
    coordinator = children.size();
    const pid_t pid = spawn(args, out_dir / "logs" / "coordinator.log", true);
    args.push_back("--continue");  // when it is started again
    children.push_back({"coordinator", pid, args});
  }

  // Who is who, for operators and for the system tests that stop or kill a service mid-run;
  // rewritten when a service is started again.
  const auto write_pids = [&] {
    std::ofstream pids(out_dir / "logs" / "pids");
    for (const auto& c : children) pids << c.name << ' ' << c.pid << '\n';
    if (recorder) pids << recorder->name << ' ' << recorder->pid << '\n';
  };
  write_pids();

  // Run until the coordinator ends (or, without one here, until a signal).
  bool early_exit = false;
  while (!foreign) {
    reap(children);
    if (coordinator && children[*coordinator].exited &&
        (children[*coordinator].signalled_by_us || !restartable("coordinator", children[*coordinator].exit_code) ||
         children[*coordinator].restarts >= kMaxRestarts))
      break;  // the run is over (or its coordinator cannot go on)
    if (!coordinator && watch->coordinator_stopped()) {
      std::printf("vantage: the run's coordinator (on host %s) has finished: stopping this host's services\n",
                  plan ? plan->host_of("coordinator").name.c_str() : "another host");
      break;
    }
    if (g_signal != 0) {
      std::printf("vantage: signal %d: stopping the run\n", g_signal.load());
      if (coordinator) {
        children[*coordinator].signalled_by_us = true;
        kill(children[*coordinator].pid, SIGINT);
      }
      break;
    }
    for (auto& c : children) {
      if (!c.exited || c.signalled_by_us) continue;
      const fs::path log = out_dir / "logs" / (c.name + ".log");
      if (supervised(c.name) && restartable(c.name, c.exit_code) && c.restarts < kMaxRestarts) {
        if (c.restart_at == Clock::time_point{}) {
          c.restart_at = Clock::now() + restart_delay(c.restarts);
          std::fprintf(stderr, "vantage_launch: %s exited with code %d: starting it again in %.0f s (restart %d of at most %d)\n",
                       c.name.c_str(), c.exit_code, restart_delay(c.restarts).count() / 1000.0, c.restarts + 1, kMaxRestarts);
        } else if (Clock::now() >= c.restart_at) {
          std::ofstream(log, std::ios::app) << fmt::format("--- vantage_launch: {} exited with code {}; started again (restart {})\n",
                                                           c.name, c.exit_code, c.restarts + 1);
          c.pid = spawn(c.args, log, c.name == "coordinator", true, restart_profile());  // its progress lines stay on the terminal
          c.exited = false;
          c.exit_code = -1;
          c.restart_at = {};
          ++c.restarts;
          write_pids();
        }
        continue;
      }
      report_failure(fmt::format("{} exited early with code {}{}: stopping the run", c.name, c.exit_code,
                                 c.restarts > 0 ? fmt::format(" after {} restarts", c.restarts) : ""),
                     log);
      early_exit = true;
    }
    if (early_exit || foreign_run_seen()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (foreign) {
    std::fprintf(stderr,
                 "vantage_launch: another run publishes on DDS domain %d: %s; stopping this run (two runs on one "
                 "domain consume each other's messages: give each its own --domain, or leave --domain out)\n",
                 domain, foreign->c_str());
  }
  // The coordinator first (it saves what was modelled), then the services write their files.
  if (coordinator && !children[*coordinator].exited) {
    std::vector<Child> just_coordinator = {children[*coordinator]};
    stop_all(just_coordinator, std::chrono::seconds(3));
    children[*coordinator] = just_coordinator[0];
  }
  // A run that ended by itself waits for the services' outputs (the registration's mesh of a large
  // model takes a few seconds); one stopped by a signal or a failure is stopped within 5 s.
  const bool finished = !early_exit && !foreign && g_signal == 0;
  // That includes a host without the coordinator whose run ended (watch saw it stop).
  stop_all(children, finished ? std::chrono::seconds(20) : std::chrono::seconds(4));
  // The recorder last, once every other process has exited, so their final messages are in.
  if (recorder) {
    std::vector<Child> just_recorder = {*recorder};
    reap(just_recorder);
    if (just_recorder[0].exited && !recorder->exited) {
      report_failure(fmt::format("the recorder exited early with code {}", just_recorder[0].exit_code),
                     out_dir / "logs" / "recorder.log");
    }
    stop_all(just_recorder, std::chrono::seconds(10));
    children.push_back(just_recorder[0]);
  }
  // Foxglove's 3D channels are computed from the raw topics after the run, not by the recorder:
  // forward kinematics, clouds and voxel cubes during the run would cost the cores the pipeline
  // uses. A run stopped by a signal is left raw (`vantage_mcap foxglove` adds them later).
  bool foxglove_failed = false;
  if (recorder && !no_foxglove && children.back().exit_code == 0 && g_signal == 0 && fs::exists(out_dir / "run.mcap")) {
    const fs::path log = out_dir / "logs" / "foxglove.log";
    const std::vector<std::string> args = {(bin / "vantage_mcap").string(), "foxglove", (out_dir / "run.mcap").string(),
                                           "--scene", scene_file.string()};
    const pid_t pid = spawn(args, log, false);
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      report_failure("adding the Foxglove channels to run.mcap failed (the raw recording is kept as it was)", log);
      foxglove_failed = true;
    }
  }
  if (discovery) {
    std::vector<Child> just_discovery = {*discovery};
    reap(just_discovery);
    if (just_discovery[0].exited)
      report_failure(fmt::format("the discovery server exited early with code {}", just_discovery[0].exit_code),
                     out_dir / "logs" / "discovery_server.log");
    stop_all(just_discovery, std::chrono::seconds(3));  // SIGINT: it exits 0
    children.push_back(just_discovery[0]);
  }

  bool clean = !early_exit && !foreign && !foxglove_failed;
  bool model_stalled = false;  // the coordinator's kExitModelStalled: the run ended, its model did not grow
  std::ofstream processes(out_dir / "processes.json");
  processes << "[\n";
  for (std::size_t i = 0; i < children.size(); ++i) {
    const auto& c = children[i];
    const bool stalled = c.name == "coordinator" && c.exit_code == kExitModelStalled;
    model_stalled = model_stalled || stalled;
    const bool ok = c.exit_code == 0 || stalled;
    clean = clean && ok;
    processes << fmt::format("  {{\"name\": \"{}\", \"exit_code\": {}, \"clean\": {}, \"restarts\": {}}}{}\n", c.name,
                             c.exit_code, ok ? "true" : "false", c.restarts, i + 1 < children.size() ? "," : "");
    std::printf("  %-13s exit %d%s%s\n", c.name.c_str(), c.exit_code,
                c.restarts > 0 ? fmt::format(" (restarted {} time{})", c.restarts, c.restarts > 1 ? "s" : "").c_str() : "",
                ok ? "" : "  <- not clean");
  }
  processes << "]\n";
  processes.close();

  if (!no_report && g_signal == 0 && !foreign && selected("coordinator")) {
    if (!fs::exists(out_dir / "run.json")) {
      // The report evaluates the coordinator's record; without one its only message would be "no run.json".
      std::fprintf(stderr, "vantage_launch: no report: the coordinator recorded no run (no %s)\n",
                   (out_dir / "run.json").c_str());
      clean = false;
    } else {
      const std::vector<std::string> args = {(bin / "vantage_report").string(), "--scene", scene_file.string(),
                                             "--run-dir", out_dir.string()};
      const pid_t pid = spawn(args, out_dir / "logs" / "report.log", true);
      int status = 0;
      waitpid(pid, &status, 0);
      if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        report_failure("the report failed", out_dir / "logs" / "report.log");
        clean = false;
      }
    }
  }
  if (model_stalled)
    std::printf("vantage: the model had stopped growing when the run ended (its last scans fused nothing): "
                "incomplete. Output in %s\n", out_dir.c_str());
  else
    std::printf("vantage: %s. Output in %s\n", clean ? "done" : "finished with problems", out_dir.c_str());
  if (foreign) return 2;
  if (g_signal != 0) return 130;
  if (!clean) return 1;
  return model_stalled ? kExitModelStalled : 0;
}

}  // namespace

// The one catch ladder (docs/contracts.md, "Exit codes"): nothing this process throws ends in std::terminate.
int main(int argc, char** argv) {
  return vantage::run_main("launch", [&] { return run_tool(argc, argv); });
}
