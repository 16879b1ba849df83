#pragma once
// The free-flying sensor: the NBV compared on the published protocol (no arm; any view on the NBV's
// viewing spheres). One process runs the real pure libraries in turn: the simulated sensor's ray
// caster at the chosen pose, the mapping core, the object model's fusion at that (known) pose, the
// NBV's targets and planner over its whole viewpoint space, and the evaluator's 5 mm coverage after
// each view. Only the sensor and the evaluator see the ground truth (the scene's meshes).

#include <cstdint>
#include <string>
#include <vector>

#include "vantage/geometry/geometry.hpp"
#include "vantage/scene/scene.hpp"

namespace vantage::freeflyer {

struct FlyerSettings {
  std::string method = "paper";  ///< paper (target cones), volumetric (information gain) or random
  int views = 10;                ///< views taken, the first included
  std::uint64_t seed = 1;        ///< the first view, the sensor's noise, the baselines' draws
  double model_voxel_m = 0.003;  ///< the object model's fusion voxel (registration's default), m
  int threads = 0;               ///< the NBV search's threads (0: all cores)
  /// The paper's targets also at the outline against empty space (nbv::TargetSettings::
  /// silhouette_targets): the object alone has no range jump there, so with jumps only its
  /// targets run out (bunny: 4 of 10 seeds ended early). The closed loop's nbv.yaml has them off.
  bool silhouette_targets = true;
};

struct FlyerView {
  int view = 0;                                              ///< 1-based
  geometry::Pose T_world_sensor = geometry::Pose::Identity();
  std::size_t model_points = 0;
  double coverage = 0.0;             ///< the evaluator's: ground-truth points with a model point within 5 mm
  double scannable_coverage = 0.0;   ///< ... of those some pose could see
  double estimate = 0.0;             ///< the NBV's own coverage estimate after the view (no ground truth)
  std::size_t targets = 0;           ///< targets held after the view
  double plan_s = 0.0;               ///< the planner's time for the view that followed (0 for the last)
  std::uint32_t chosen_targets = 0;  ///< targets the next view sees by the paper's count
};

struct FlyerRun {
  std::vector<FlyerView> views;
  std::string ended = "view budget";  ///< or why it stopped early (no targets, no candidates)
  double scannable_fraction = 0.0;    ///< of the ground-truth points, those some pose could see
};

/// The scene as the free flyer has it: the object alone, floating, as the published protocols have
/// it (no supports, no obstacles); the ROI reaches 2 cm further down (a scene's box starts above
/// its support) and the imaging workspace is centred on it, so the viewing spheres lie inside.
scene::Scene flyer_scene(const scene::Scene& scene);

/// Runs `settings.views` views on `flyer_scene(scene)`. Throws ConfigError for a bad
/// method or settings the cores refuse.
FlyerRun run(const scene::Scene& scene, const FlyerSettings& settings);

}  // namespace vantage::freeflyer
