// vantage_launch: starts every Vantage service as its own process on this machine, runs one
// modelling run to its end, stops everything cleanly, and writes the report. The recorder
// (vantage_record) starts first and stops last, so runs/<x>/run.mcap holds all the run's traffic.
//
// The services are the same binaries a multi-host deployment starts by hand or from unit files
// (deploy/systemd/); --only and --skip select which run here.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "vantage/config/yaml.hpp"
#include "vantage/dds/domain.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

std::atomic<int> g_signal{0};
// The coordinator's exit code for a run that ended while its model had stopped growing
// (services/coordinator/README.md); the launcher passes it on.
constexpr int kExitModelStalled = 4;
void on_signal(int signal) { g_signal = signal; }

struct Child {
  std::string name;
  pid_t pid = -1;
  bool exited = false;
  int exit_code = -1;
  bool signalled_by_us = false;
};

fs::path executable_dir() { return fs::canonical("/proc/self/exe").parent_path(); }

// Starts `args` with stdout+stderr to `log` (and, for the coordinator, also to our stdout via tee-like
// inheritance: we simply leave its stdout on the terminal).
pid_t spawn(const std::vector<std::string>& args, const fs::path& log, bool keep_stdout) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  setpgid(0, 0);  // own process group: the terminal's Ctrl-C reaches only the launcher, which relays it
  const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    if (!keep_stdout) dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    close(fd);
  }
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  execv(argv[0], argv.data());
  std::fprintf(stderr, "vantage_launch: cannot execute %s: %s\n", argv[0], std::strerror(errno));
  _exit(127);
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

std::string timestamp() {
  const std::time_t now = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&now));
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Vantage: autonomous 3D object modelling. Starts every service as a process, runs one modelling "
               "run on a scene, stops everything and writes the report."};
  std::string scene = "bunny";
  std::string out;
  std::string method = "paper";
  int max_views = 0;
  int domain = -1;
  unsigned seed = 1;
  std::vector<std::string> only, skip;
  bool no_report = false;
  bool no_record = false;
  app.add_option("--scene", scene, "scene name (config/scenes/<name>.yaml) or a scene file")->capture_default_str();
  app.add_option("--out", out, "output folder (default: runs/<scene>-<time>)");
  app.add_option("--method", method, "view planner: paper, volumetric or random")
      ->check(CLI::IsMember({"paper", "volumetric", "random"}))
      ->capture_default_str();
  app.add_option("--max-views", max_views, "view budget (0: the coordinator's default, 150)");
  std::optional<double> compute_budget;
  app.add_option("--compute-budget", compute_budget,
                 "planning compute per iteration shared out among the motion requests, s (0: no limit; default 1)")
      ->check(CLI::Range(0.0, 60.0));
  app.add_option("--domain", domain, "DDS domain id (default: one in 20..232 no other run or test on this host holds)");
  app.add_option("--seed", seed, "seed for noise and sampling")->capture_default_str();
  app.add_option("--only", only, "start only these services (others run elsewhere; recorder is one of them)");
  app.add_option("--skip", skip, "do not start these services (they run elsewhere; recorder is one of them)");
  app.add_flag("--no-report", no_report, "skip the ground-truth evaluation and report");
  app.add_flag("--no-record", no_record, "do not record the run's DDS traffic (run.mcap)");
  CLI11_PARSE(app, argc, argv);

  fs::path scene_file = scene;
  if (!fs::exists(scene_file)) scene_file = vantage::config::resolve(fs::path("config/scenes") / (scene + ".yaml"));
  if (!fs::exists(scene_file)) {
    std::fprintf(stderr, "vantage_launch: no scene '%s' (looked for %s)\n", scene.c_str(), scene_file.c_str());
    return 2;
  }
  scene_file = fs::canonical(scene_file);
  const std::string scene_name = scene_file.stem().string();
  const std::string run_id = fmt::format("{}-{}", scene_name, timestamp());
  fs::path out_dir = out.empty() ? fs::path("runs") / run_id : fs::path(out);
  fs::create_directories(out_dir / "logs");
  out_dir = fs::canonical(out_dir);
  if (domain < 0) domain = vantage::dds::reserve_domain_id(20, 213);  // away from the default domain 0, and from other runs and tests

  const fs::path bin = executable_dir();
  const std::vector<std::string> services = {"arm_sim", "sensor_sim", "mapping", "registration", "nbv", "motion"};
  const auto selected = [&](const std::string& s) {
    if (!only.empty() && std::find(only.begin(), only.end(), s) == only.end()) return false;
    return std::find(skip.begin(), skip.end(), s) == skip.end();
  };
  const std::vector<std::string> common = {"--scene", scene_file.string(), "--out", out_dir.string(), "--domain",
                                           std::to_string(domain), "--run-id", run_id, "--seed", std::to_string(seed)};

  // Registration's OpenMP threads must not spin-wait: on 2 cores they would starve every other process.
  setenv("OMP_WAIT_POLICY", "passive", 0);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::printf("vantage: scene %s, method %s, run %s, DDS domain %d\n  output: %s\n", scene_name.c_str(),
              method.c_str(), run_id.c_str(), domain, out_dir.c_str());
  std::fflush(stdout);

  // The recorder first, so that it misses nothing: once its readers exist (its ready file), every
  // writer that appears later is matched by discovery before the coordinator sends its first request.
  std::optional<Child> recorder;
  if (!no_record && selected("recorder")) {
    const fs::path ready = out_dir / "logs" / "recorder.ready";
    fs::remove(ready);
    std::vector<std::string> args = {(bin / "vantage_record").string()};
    args.insert(args.end(), common.begin(), common.end());
    args.insert(args.end(), {"--method", method, "--ready-file", ready.string()});
    if (!fs::exists(args[0])) {
      std::fprintf(stderr, "vantage_launch: the recorder is not built (%s); --no-record runs without it\n", args[0].c_str());
      return 2;
    }
    recorder = Child{"recorder", spawn(args, out_dir / "logs" / "recorder.log", false)};
    const auto deadline = Clock::now() + std::chrono::seconds(10);
    std::vector<Child> just_recorder = {*recorder};
    while (!fs::exists(ready) && Clock::now() < deadline && g_signal == 0) {
      reap(just_recorder);
      if (just_recorder[0].exited) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    *recorder = just_recorder[0];
    if (recorder->exited) {
      std::fprintf(stderr, "vantage_launch: the recorder exited with code %d (see %s): this run is not recorded\n",
                   recorder->exit_code, (out_dir / "logs" / "recorder.log").c_str());
    } else if (!fs::exists(ready)) {
      std::fprintf(stderr, "vantage_launch: the recorder is not ready after 10 s: starting the run anyway\n");
    }
    fs::remove(ready);
  }

  std::vector<Child> children;
  for (const auto& s : services) {
    if (!selected(s)) continue;
    std::vector<std::string> args = {(bin / ("vantage_" + s)).string()};
    args.insert(args.end(), common.begin(), common.end());
    if (!fs::exists(args[0])) {
      std::fprintf(stderr, "vantage_launch: %s is not built (%s)\n", s.c_str(), args[0].c_str());
      if (recorder) children.push_back(*recorder);
      stop_all(children, std::chrono::seconds(3));
      return 2;
    }
    children.push_back({s, spawn(args, out_dir / "logs" / (s + ".log"), false)});
  }

  std::optional<std::size_t> coordinator;
  if (selected("coordinator")) {
    std::vector<std::string> args = {(bin / "vantage_coordinator").string()};
    args.insert(args.end(), common.begin(), common.end());
    args.insert(args.end(), {"--method", method});
    if (max_views > 0) args.insert(args.end(), {"--max-views", std::to_string(max_views)});
    if (compute_budget) args.insert(args.end(), {"--compute-budget", fmt::format("{}", *compute_budget)});
    coordinator = children.size();
    children.push_back({"coordinator", spawn(args, out_dir / "logs" / "coordinator.log", true)});
  }

  {  // Who is who, for operators and for the system test that stops the coordinator mid-run.
    std::ofstream pids(out_dir / "logs" / "pids");
    for (const auto& c : children) pids << c.name << ' ' << c.pid << '\n';
    if (recorder) pids << recorder->name << ' ' << recorder->pid << '\n';
  }

  // Run until the coordinator ends (or, without one here, until a signal).
  bool early_exit = false;
  while (true) {
    reap(children);
    if (coordinator && children[*coordinator].exited) break;
    if (g_signal != 0) {
      std::printf("vantage: signal %d: stopping the run\n", g_signal.load());
      if (coordinator) {
        children[*coordinator].signalled_by_us = true;
        kill(children[*coordinator].pid, SIGINT);
      }
      break;
    }
    for (const auto& c : children) {
      if (c.exited && !c.signalled_by_us) {
        std::fprintf(stderr, "vantage_launch: %s exited early with code %d (see %s): stopping the run\n",
                     c.name.c_str(), c.exit_code, (out_dir / "logs" / (c.name + ".log")).c_str());
        early_exit = true;
      }
    }
    if (early_exit) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // The coordinator first (it saves what was modelled), then the services write their files.
  if (coordinator && !children[*coordinator].exited) {
    std::vector<Child> just_coordinator = {children[*coordinator]};
    stop_all(just_coordinator, std::chrono::seconds(3));
    children[*coordinator] = just_coordinator[0];
  }
  // A run that ended by itself waits for the services' outputs (the registration's mesh of a large
  // model takes a few seconds); one stopped by a signal or a failure is stopped within 5 s.
  const bool finished = !early_exit && g_signal == 0;
  stop_all(children, finished ? std::chrono::seconds(20) : std::chrono::seconds(4));
  // The recorder last, once every other process has exited, so their final messages are in.
  if (recorder) {
    std::vector<Child> just_recorder = {*recorder};
    reap(just_recorder);
    if (just_recorder[0].exited) {
      std::fprintf(stderr, "vantage_launch: the recorder exited early with code %d (see %s)\n",
                   just_recorder[0].exit_code, (out_dir / "logs" / "recorder.log").c_str());
    }
    stop_all(just_recorder, std::chrono::seconds(10));
    children.push_back(just_recorder[0]);
  }

  bool clean = !early_exit;
  bool model_stalled = false;  // the coordinator's kExitModelStalled: the run ended, its model did not grow
  std::ofstream processes(out_dir / "processes.json");
  processes << "[\n";
  for (std::size_t i = 0; i < children.size(); ++i) {
    const auto& c = children[i];
    const bool stalled = c.name == "coordinator" && c.exit_code == kExitModelStalled;
    model_stalled = model_stalled || stalled;
    const bool ok = c.exit_code == 0 || stalled;
    clean = clean && ok;
    processes << fmt::format("  {{\"name\": \"{}\", \"exit_code\": {}, \"clean\": {}}}{}\n", c.name, c.exit_code,
                             ok ? "true" : "false", i + 1 < children.size() ? "," : "");
    std::printf("  %-13s exit %d%s\n", c.name.c_str(), c.exit_code, ok ? "" : "  <- not clean");
  }
  processes << "]\n";
  processes.close();

  if (!no_report && g_signal == 0 && fs::exists(bin / "vantage_report")) {
    const std::vector<std::string> args = {(bin / "vantage_report").string(), "--scene", scene_file.string(),
                                           "--run-dir", out_dir.string()};
    const pid_t pid = spawn(args, out_dir / "logs" / "report.log", true);
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      std::fprintf(stderr, "vantage_launch: the report failed (see %s)\n", (out_dir / "logs" / "report.log").c_str());
      clean = false;
    }
  }
  if (model_stalled)
    std::printf("vantage: the model had stopped growing when the run ended (its last scans fused nothing): "
                "incomplete. Output in %s\n", out_dir.c_str());
  else
    std::printf("vantage: %s. Output in %s\n", clean ? "done" : "finished with problems", out_dir.c_str());
  if (g_signal != 0) return 130;
  if (!clean) return 1;
  return model_stalled ? kExitModelStalled : 0;
}
