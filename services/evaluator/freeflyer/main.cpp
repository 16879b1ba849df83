// vantage_freeflyer: the NBV without an arm (freeflyer.hpp), over seeds and methods, with a table
// of the coverage after the last view beside the figures PB-NBV (RA-L 2025) published for its own
// protocol.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fmt/format.h>
#include <algorithm>
#include <map>
#include <string>
#include <vector>

#include "freeflyer.hpp"
#include "vantage/core/error.hpp"
#include "vantage/core/process.hpp"
#include "vantage/core/view_method.hpp"
#include "vantage/core/summary.hpp"

namespace {

// PB-NBV, RA-L 2025, its table of coverage after 10 views (as issue 27 and docs/figures.md quote it).
struct Published {
  const char* method;
  double coverage_pct;
};
constexpr Published kPublished[] = {{"PB-NBV", 98.4}, {"MCMF", 88.5}, {"SCVP", 86.1}, {"NBV-Net", 85.4}, {"SEE", 73.2}};

}  // namespace

namespace {

int run_tool(int argc, char** argv) {
  using namespace vantage;
  CLI::App app{"Free-flying sensor: the NBV over its whole viewpoint space, no arm; coverage by the 5 mm protocol"};
  std::string scene_name = "bunny";
  std::vector<std::string> methods = {"paper", "volumetric", "random"};
  std::vector<std::uint64_t> seeds = {1, 2, 3, 4, 5};
  freeflyer::FlyerSettings settings;
  bool quiet = false;
  app.add_option("--scene", scene_name, "scene name or file")->capture_default_str();
  app.add_option("--methods", methods, "view planners")->check(CLI::Validator(vantage::view_method_problem, "METHOD"))->capture_default_str();
  app.add_option("--seeds", seeds, "seeds (first view, noise, the baselines' draws)")->capture_default_str();
  app.add_option("--views", settings.views, "views per run, the first included")->check(CLI::Range(1, 1000))->capture_default_str();
  app.add_option("--threads", settings.threads, "NBV search threads (0: all cores)")->capture_default_str();
  bool no_silhouettes = false;
  app.add_flag("--no-silhouettes", no_silhouettes,
               "the paper's targets from range jumps only, as the closed loop's nbv.yaml has them (none at the outline against empty space)");
  app.add_flag("--quiet", quiet, "only the table");
  CLI11_PARSE(app, argc, argv);

  settings.silhouette_targets = !no_silhouettes;
  const scene::Scene scene = scene::load_scene(scene::resolve_scene_path(scene_name));
  // per method: final coverage, final scannable coverage, mean planning time per view, per seed
  std::map<std::string, std::vector<double>> cov, scov, plan;
  std::map<std::string, int> early;
  // per method and view: coverage summed over seeds (a run that ended early keeps its last)
  std::map<std::string, std::vector<double>> by_view;
  std::vector<std::string> ended;
  double scannable_fraction = 0.0;
  for (const auto& method : methods) {
    for (std::uint64_t seed : seeds) {
      settings.method = method;
      settings.seed = seed;
      const auto r = freeflyer::run(scene, settings);
      scannable_fraction = r.scannable_fraction;
      double plan_sum = 0.0;
      int planned = 0;
      for (const auto& v : r.views) {
        if (!quiet) {
          const auto o = v.T_world_sensor.translation();
          std::printf("%-10s seed %-3llu view %2d  coverage %5.1f %%  scannable %5.1f %%  estimate %5.1f %%  model %6zu pts  "
                      "targets %5zu  at (%.2f %.2f %.2f)  plan %.3f s\n",
                      method.c_str(), static_cast<unsigned long long>(seed), v.view, 100 * v.coverage,
                      100 * v.scannable_coverage, 100 * v.estimate, v.model_points, v.targets, o.x(), o.y(), o.z(), v.plan_s);
        }
        if (v.view < static_cast<int>(r.views.size())) {
          plan_sum += v.plan_s;
          ++planned;
        }
      }
      if (r.ended != "view budget") {
        ended.push_back(fmt::format("{} seed {}: {}", method, seed, r.ended));
        ++early[method];
      }
      auto& curve = by_view[method];
      curve.resize(static_cast<std::size_t>(settings.views), 0.0);
      for (int k = 0; k < settings.views; ++k) {
        curve[static_cast<std::size_t>(k)] += 100 * r.views[std::min<std::size_t>(static_cast<std::size_t>(k), r.views.size() - 1)].coverage;
      }
      cov[method].push_back(100 * r.views.back().coverage);
      scov[method].push_back(100 * r.views.back().scannable_coverage);
      plan[method].push_back(planned ? plan_sum / planned : 0.0);
      if (!quiet) std::fflush(stdout);
    }
  }
  std::printf("\nfree flyer on %s (the object alone), %d views, seeds", scene.setup.name.c_str(), settings.views);
  for (auto s : seeds) std::printf(" %llu", static_cast<unsigned long long>(s));
  std::printf("; scannable from some pose: %.1f %% of the surface; targets from range jumps%s\n", 100 * scannable_fraction,
              settings.silhouette_targets ? " and silhouettes" : " only");
  std::printf("%-28s %6s %8s %6s %8s %15s %11s %12s\n", "method", "runs", "coverage", "sd", "worst", "scannable cov.",
              "plan s/view", "ended early");
  for (const auto& method : methods) {
    const auto c = summarize(cov[method]);
    const auto s = summarize(scov[method]);
    const auto p = summarize(plan[method]);
    std::printf("%-28s %6zu %7.1f%% %6.1f %7.1f%% %14.1f%% %11.3f %12d\n", ("ours: " + method).c_str(), c.count, c.mean,
                c.sd, c.min, s.mean, p.mean, early[method]);
  }
  std::printf("published (PB-NBV, RA-L 2025: their sensor, view sphere and coverage measure; not re-run by us):\n");
  for (const auto& p : kPublished) std::printf("%-28s %6s %7.1f%%\n", p.method, "-", p.coverage_pct);
  std::printf("coverage: ground-truth points (10,000 by area) with a model point within 5 mm, after the last view\n");
  std::printf("mean coverage after each view (%%; a run that ended early keeps its last):\n");
  for (const auto& method : methods) {
    std::printf("  %-10s", method.c_str());
    for (double sum : by_view[method]) std::printf(" %5.1f", sum / static_cast<double>(seeds.size()));
    std::printf("\n");
  }
  for (const auto& e : ended) std::printf("ended early: %s\n", e.c_str());
  return 0;
}

}  // namespace

// The one catch ladder (docs/contracts.md, "Exit codes"): nothing this process throws ends in std::terminate.
int main(int argc, char** argv) {
  return vantage::run_main("freeflyer", [&] { return run_tool(argc, argv); });
}
