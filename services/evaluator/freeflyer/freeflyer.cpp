#include "freeflyer.hpp"

#include <fmt/format.h>

#include <random>

#include "vantage/core/error.hpp"
#include "vantage/core/view_method.hpp"
#include "vantage/evaluator/evaluator.hpp"
#include "vantage/mapping/mapping_core.hpp"
#include "vantage/nbv/coverage.hpp"
#include "vantage/nbv/planner.hpp"
#include "vantage/registration/object_model.hpp"
#include "vantage/sensor_sim/scanner.hpp"

namespace vantage::freeflyer {

namespace {

Eigen::AlignedBox3d roi_box(const scene::RegionOfInterest& roi) {
  const Eigen::Vector3d h = roi.half_extents_m ? *roi.half_extents_m : Eigen::Vector3d::Constant(roi.radius_m);
  return {roi.center_m - h, roi.center_m + h};
}

// The ground-truth side: the simulated sensor, which alone reads the scene's meshes.
class Sensor {
 public:
  Sensor(const scene::Scene& scene, std::uint64_t seed)
      : scanner_(scene.setup.sensor.spec, noise_of(scene.setup.sensor.noise, seed)) {
    if (auto ok = scanner_.caster().add_static(scene.world.merged()); !ok) throw ConfigError(ok.error().message);
  }
  sensor_model::RangeImage scan(const geometry::Pose& T_world_sensor, std::uint64_t sequence) {
    sensor_sim::ReportedState reported;  // a free flyer knows its pose exactly
    reported.sequence = sequence;
    reported.T_world_sensor = T_world_sensor;
    auto image = scanner_.scan(T_world_sensor, reported, {});
    if (!image) throw ConfigError(fmt::format("scan {}: {}", sequence, image.error().message));
    return std::move(*image);
  }

 private:
  static sensor_sim::NoiseSettings noise_of(const scene::NoiseSetup& setup, std::uint64_t seed) {
    sensor_sim::NoiseSettings noise;
    noise.enabled = setup.enabled;
    noise.seed = seed;
    noise.clip_sigma = setup.clip_sigma;
    return noise;
  }
  sensor_sim::Scanner scanner_;
};

// The planning side: built from the SceneSetup only (what the services know), fed range images.
class Pipeline {
 public:
  Pipeline(const scene::SceneSetup& setup, const FlyerSettings& settings)
      : rays_(setup.sensor.spec),
        mapping_(grid_of(setup.workspace), mapping::MappingSettings{}),
        model_(model_settings(setup, settings)),
        targets_(target_settings(settings), roi_box(setup.roi)),
        planner_(setup.roi.center_m, setup.sensor.spec, planner_settings(setup, settings)) {
    // No arm: every position of the viewing spheres inside the imaging workspace may be taken.
    planner_.restrict_positions(setup.workspace.box());
  }

  const nbv::NbvPlanner& planner() const { return planner_; }

  void add(const sensor_model::RangeImage& image) {
    if (auto ok = mapping_.integrate(image); !ok) throw ConfigError(fmt::format("mapping: {}", ok.error().message));
    std::vector<Eigen::Vector3f> points;
    for (const auto& p : sensor_model::to_points(image, rays_)) points.push_back(p.point);
    model_.fuse(points, image.T_world_sensor.translation());
    if (auto st = targets_.add_scan(image, rays_, image.T_world_sensor); !st) {
      throw ConfigError(fmt::format("targets: {}", st.error().message));
    }
  }

  std::vector<Eigen::Vector3f> model_points() const {
    std::vector<Eigen::Vector3f> out;
    out.reserve(model_.size());
    for (const auto& p : model_.points()) out.push_back(p.position_m);
    return out;
  }
  std::size_t target_count() const { return targets_.size(); }

  // As the nbv node answers a request: prune what the map resolved, estimate, then plan.
  double estimate() {
    targets_.prune_resolved(mapping_.map().occupancy());
    std::vector<Eigen::Vector3d> targets;
    for (const auto& t : targets_.targets()) targets.push_back(t.position_m);
    const auto points = model_points();
    return nbv::estimate_coverage(points, targets, mapping_.map().occupancy(), targets_.roi(),
                                  nbv::TargetSettings{}.spacing_m)
        .value();
  }
  Expected<nbv::PlanResult> plan(nbv::Method method, std::uint64_t sequence) {
    const auto points = model_points();
    nbv::PlanInput input;
    input.targets = targets_.mutable_targets();
    input.map = &mapping_.map().occupancy();
    input.model_points = points;
    input.sequence = sequence;
    return planner_.plan(input, method);
  }

 private:
  static map::GridSpec grid_of(const scene::Workspace& ws) {
    map::GridSpec grid;
    grid.origin_m = ws.origin_m;
    grid.voxel_m = ws.voxel_m;
    grid.dims = ws.dims();
    return grid;
  }
  static registration::ModelSettings model_settings(const scene::SceneSetup& setup, const FlyerSettings& settings) {
    registration::ModelSettings m;
    const auto box = roi_box(setup.roi);
    m.roi = {box.min(), box.max()};
    m.voxel_m = settings.model_voxel_m;
    return m;
  }
  static nbv::TargetSettings target_settings(const FlyerSettings& settings) {
    nbv::TargetSettings t;
    t.silhouette_targets = settings.silhouette_targets;
    return t;
  }
  static nbv::PlannerSettings planner_settings(const scene::SceneSetup& setup, const FlyerSettings& settings) {
    nbv::PlannerSettings p;  // the defaults are services/nbv/nbv.yaml's
    if (!setup.roi.view_radii_m.empty()) p.space.radii_m = setup.roi.view_radii_m;
    p.search.threads = settings.threads;
    p.baseline.seed = settings.seed;
    return p;
  }

  sensor_model::RayTable rays_;
  mapping::MappingCore mapping_;
  registration::ObjectModel model_;
  nbv::TargetSet targets_;
  nbv::NbvPlanner planner_;
};

// The first view: a seeded draw among the enabled positions of the NBV's own viewpoint space,
// looking at the ROI centre (the published protocols start from a random view on their sphere).
geometry::Pose first_view(const nbv::ViewpointSpace& space, std::uint64_t seed) {
  std::vector<std::uint32_t> enabled;
  for (std::uint32_t p = 0; p < space.position_count(); ++p) {
    if (space.position_enabled(p)) enabled.push_back(p);
  }
  if (enabled.empty()) throw ConfigError("no viewpoint position inside the workspace");
  std::mt19937_64 rng(seed);
  const Eigen::Vector3d o = space.position(enabled[rng() % enabled.size()]);
  return geometry::look_along(o, space.center() - o, 0.0);
}

}  // namespace

scene::Scene flyer_scene(const scene::Scene& scene) {
  scene::Scene out = scene;
  out.world.obstacles.clear();
  auto& roi = out.setup.roi;
  Eigen::Vector3d h = roi.half_extents_m ? *roi.half_extents_m : Eigen::Vector3d::Constant(roi.radius_m);
  constexpr double kDown = 0.02;  // the box of a scene starts above its support
  roi.center_m.z() -= kDown / 2;
  h.z() += kDown / 2;
  roi.half_extents_m = h;
  roi.radius_m = h.norm();
  out.setup.workspace.origin_m = roi.center_m - out.setup.workspace.size_m / 2;
  return out;
}

FlyerRun run(const scene::Scene& input_scene, const FlyerSettings& settings) {
  if (settings.views < 1) throw ConfigError(fmt::format("views {}: at least 1", settings.views));
  const auto parsed = parse_view_method(settings.method);
  if (!parsed) throw ConfigError(parsed.error().message);
  const nbv::Method method = *parsed;
  const scene::Scene scene = flyer_scene(input_scene);
  Sensor sensor(scene, settings.seed);
  Pipeline pipeline(scene.setup, settings);
  evaluator::EvaluatorSettings es;
  const auto created = evaluator::Evaluator::create(scene, es);  // no reachability: any pose
  if (!created) throw ConfigError(created.error().message);  // as the sensor's refusal of the same mesh
  const evaluator::Evaluator& judge = *created;

  FlyerRun out;
  out.scannable_fraction = judge.scannable_result().mask.empty() ? 0.0 : [&] {
    std::size_t n = 0;
    for (auto m : judge.scannable()) n += m;
    return static_cast<double>(n) / static_cast<double>(judge.scannable().size());
  }();
  geometry::Pose T = first_view(pipeline.planner().space(), settings.seed);
  for (int v = 1; v <= settings.views; ++v) {
    pipeline.add(sensor.scan(T, static_cast<std::uint64_t>(v)));
    FlyerView view;
    view.view = v;
    view.T_world_sensor = T;
    const auto points = pipeline.model_points();
    const auto report = judge.evaluate(points);
    view.model_points = points.size();
    view.coverage = report.coverage;
    view.scannable_coverage = report.scannable_coverage;
    view.estimate = pipeline.estimate();
    view.targets = pipeline.target_count();
    if (v < settings.views) {
      if (method == nbv::Method::kPaper && pipeline.target_count() == 0) {
        out.views.push_back(view);
        out.ended = fmt::format("no targets left after view {}", v);
        break;
      }
      auto plan = pipeline.plan(method, static_cast<std::uint64_t>(v));
      if (!plan) throw ConfigError(fmt::format("plan after view {}: {}", v, plan.error().message));
      view.plan_s = plan->total_ms / 1e3;
      if (plan->candidates.empty()) {
        out.views.push_back(view);
        out.ended = fmt::format("no candidate after view {}", v);
        break;
      }
      view.chosen_targets = plan->candidates.front().count;
      T = plan->candidates.front().T_world_sensor;
    }
    out.views.push_back(view);
  }
  return out;
}

}  // namespace vantage::freeflyer
