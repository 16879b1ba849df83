// vantage_compare: the comparison harness. Runs the whole system (vantage_launch, every service
// its own process) for each scene x view planner x seed with the same view budget, then prints one
// table from the run reports: views to reach 80/90/95 % ground-truth coverage of the scannable
// surface, final coverage (also with the model registered to the object), path length and planning
// time per view; then a summary per scene and method over the seeds (compare_summary.hpp). Each
// run is recorded (its run.mcap) like any vantage_launch run unless --no-record.

#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "compare_summary.hpp"

#include "vantage/core/process.hpp"
#include "vantage/core/view_method.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

int run_process(std::vector<std::string> args) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::optional<int> views_to_n(const json& iterations, double threshold) {
  for (const auto& it : iterations) {
    if (it.contains("ground_truth") && it["ground_truth"].at("scannable_coverage").get<double>() >= threshold) {
      return it.at("iteration").get<int>();
    }
  }
  return std::nullopt;
}

std::string views_to(const json& iterations, double threshold) {
  const auto n = views_to_n(iterations, threshold);
  return n ? std::to_string(*n) : "-";
}

}  // namespace

namespace {

int run_tool(int argc, char** argv) {
  CLI::App app{"Vantage comparison harness: the paper's NBV against volumetric information gain and random views"};
  std::vector<std::string> scenes = {"bunny", "chair"};
  std::vector<std::string> methods = {"paper", "volumetric", "random"};
  std::vector<unsigned> seeds = {1};
  int max_views = 20;
  std::string out = "runs/compare";
  app.add_option("--scenes", scenes, "scene names or files")->capture_default_str();
  app.add_option("--methods", methods, "view planners")->check(CLI::Validator(vantage::view_method_problem, "METHOD"))->capture_default_str();
  app.add_option("--seeds", seeds, "seeds (noise and sampling)")->capture_default_str();
  app.add_option("--max-views", max_views, "the same view budget for every run")->capture_default_str();
  app.add_option("--out", out, "folder for the runs and the table")->capture_default_str();
  bool no_record = false;
  app.add_flag("--no-record", no_record, "do not record the runs (each run records its run.mcap by default)");
  bool no_foxglove = false;
  app.add_flag("--no-foxglove", no_foxglove, "record the raw topics only (no foxglove/ 3D channels added after each run)");
  CLI11_PARSE(app, argc, argv);

  const fs::path bin = fs::canonical("/proc/self/exe").parent_path();
  fs::create_directories(out);
  std::vector<std::string> rows;
  std::vector<vantage::compare::RunRow> runs;
  int failed = 0;
  const std::string header =
      fmt::format("{:<10} {:<11} {:>4} {:>6} {:>7} {:>6} {:>6} {:>6} {:>9} {:>10} {:>9} {:>8} {:>8} {:>10} {:>9} {:>9} {:>7} {:>8} {:>8} {:>10} {:>10}  {}",
                  "scene", "method", "seed", "views", "explore", "->80%", "->90%", "->95%", "coverage", "scannable",
                  "estimate", "unfused", "far_pts", "registered", "offset_mm", "underside", "beneath", "joint_rad", "sensor_m", "plan_s/view",
                  "max_plan_s", "ended");
  for (const auto& scene : scenes) {
    for (const auto& method : methods) {
      for (unsigned seed : seeds) {
        const fs::path run_dir = fs::path(out) / fmt::format("{}-{}-{}", fs::path(scene).stem().string(), method, seed);
        fs::remove_all(run_dir);
        std::printf("== %s / %s / seed %u -> %s\n", scene.c_str(), method.c_str(), seed, run_dir.c_str());
        std::fflush(stdout);
        std::vector<std::string> args = {(bin / "vantage_launch").string(), "--scene", scene, "--method", method,
                                         "--seed", std::to_string(seed), "--max-views", std::to_string(max_views),
                                         "--out", run_dir.string()};
        if (no_record) args.push_back("--no-record");
        if (no_foxglove) args.push_back("--no-foxglove");
        const int code = run_process(args);
        if (!fs::exists(run_dir / "report.json")) {
          rows.push_back(fmt::format("{:<10} {:<11} {:>4}  run failed (exit {}), see {}", scene, method, seed, code,
                                     (run_dir / "logs").string()));
          ++failed;
          continue;
        }
        std::ifstream in(run_dir / "report.json");
        std::stringstream text;
        text << in.rdbuf();
        const json r = json::parse(text.str());
        const auto& its = r.at("iterations");
        double planning = 0.0, coverage = 0.0, scannable = 0.0, underside = 0.0, far = 0.0;
        int exploration = 0;
        for (const auto& it : its) {
          planning += it.at("planning_compute_s").get<double>();
          exploration += it.value("phase", std::string()) == "exploration";
        }
        // The final model registered to the object: the arm's calibration error anchors the model
        // a few mm off (the first scan's pose), which the 5 mm coverage test counts against it.
        // "-" when the report has none (the evaluator could not register it): 0 % would read as a figure.
        std::string registered = "-", offset_mm = "-";
        if (r.contains("final_registered")) {
          registered = fmt::format("{:.1f}%", 100 * r["final_registered"].at("scannable_coverage").get<double>());
          offset_mm = fmt::format("{:.1f}", 1e3 * r["final_registered"].at("offset_m").get<double>());
        }
        if (!its.empty() && its.back().contains("ground_truth")) {
          coverage = its.back()["ground_truth"].at("coverage").get<double>();
          scannable = its.back()["ground_truth"].at("scannable_coverage").get<double>();
          underside = its.back()["ground_truth"].value("underside_coverage", 0.0);
          far = its.back()["ground_truth"].value("accuracy_far_fraction", 0.0);
        }
        // Scans from beneath the object looking up (the paper's Figure 4: under the chair's seat).
        const std::string beneath =
            r.contains("scans_beneath_object") ? std::to_string(r["scans_beneath_object"].size()) : std::string("-");
        rows.push_back(fmt::format(
            "{:<10} {:<11} {:>4} {:>6} {:>7} {:>6} {:>6} {:>6} {:>8.1f}% {:>9.1f}% {:>8.1f}% {:>8} {:>7.2f}% {:>10} {:>9} {:>8.1f}% {:>7} {:>8.2f} {:>8.2f} {:>10.3f} {:>10.3f}  {}",
            r.at("scene").get<std::string>(), method, seed, its.size(), exploration, views_to(its, 0.80),
            views_to(its, 0.90), views_to(its, 0.95), 100 * coverage, 100 * scannable,
            its.empty() ? 0.0 : 100 * its.back().at("coverage_estimate").get<double>(),
            fmt::format("{}/{}", r.value("modelling_scans_unfused", 0), r.value("modelling_scans", 0)), 100 * far, registered, offset_mm,
            100 * underside, beneath, r.at("joint_path_rad").get<double>(), r.at("cartesian_path_m").get<double>(),
            its.empty() ? 0.0 : planning / static_cast<double>(its.size()), r.value("max_planning_compute_s", 0.0),
            r.at("termination").get<std::string>() + (code == 4 ? " [exit 4: model stalled]" : "")));
        vantage::compare::RunRow row;
        row.scene = r.at("scene").get<std::string>();
        row.method = method;
        row.seed = seed;
        row.views = static_cast<int>(its.size());
        row.exploration_views = exploration;
        row.views_to_90 = views_to_n(its, 0.90);
        row.views_to_95 = views_to_n(its, 0.95);
        row.scannable_coverage = scannable;
        row.estimate = its.empty() ? 0.0 : its.back().at("coverage_estimate").get<double>();
        row.sensor_travel_m = r.at("cartesian_path_m").get<double>();
        row.plan_s_per_view = its.empty() ? 0.0 : planning / static_cast<double>(its.size());
        row.max_plan_s = r.value("max_planning_compute_s", 0.0);
        row.modelling_scans = r.value("modelling_scans", 0);
        row.modelling_scans_unfused = r.value("modelling_scans_unfused", 0);
        runs.push_back(row);
      }
    }
  }
  std::ofstream table(fs::path(out) / "table.txt");
  std::printf("\n%s\n", header.c_str());
  table << header << '\n';
  for (const auto& row : rows) {
    std::printf("%s\n", row.c_str());
    table << row << '\n';
  }
  // Over seeds: mean, standard deviation and the worst seed of each figure.
  const std::string summary = vantage::compare::format_summary(vantage::compare::summarize_runs(runs));
  std::printf("\n%s", summary.c_str());
  table << '\n' << summary;
  if (failed > 0) {
    std::printf("%d runs failed and are not in the summary\n", failed);
    table << failed << " runs failed and are not in the summary\n";
  }
  std::printf("\nviews to reach a ground-truth coverage of the scannable surface; table in %s\n",
              (fs::path(out) / "table.txt").c_str());
  return 0;
}

}  // namespace

// The one catch ladder (docs/contracts.md, "Exit codes"): nothing this process throws ends in std::terminate.
int main(int argc, char** argv) {
  return vantage::run_main("compare", [&] { return run_tool(argc, argv); });
}
