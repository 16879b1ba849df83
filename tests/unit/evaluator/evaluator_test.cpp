// The evaluator against ground truth: samples on the mesh, exact distances, known coverages.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <cstring>
#include <unistd.h>

#include "vantage/evaluator/evaluator.hpp"
#include "vantage/evaluator/reachability.hpp"
#include "vantage/scene/mesh_io.hpp"
#include "vantage/scene/primitives.hpp"
#include "vantage/scene/scene.hpp"

namespace vantage::evaluator {
namespace {

using geometry::TriangleMesh;
const std::filesystem::path kScenes = std::filesystem::path(VANTAGE_SOURCE_DIR) / "config/scenes";

double brute_distance(const TriangleMesh& m, const Eigen::Vector3d& p) {
  // Dense reference: project onto each triangle's plane if inside, else onto its edges.
  double best = 1e9;
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d a = m.vertices[static_cast<std::size_t>(t[0])].cast<double>();
    const Eigen::Vector3d b = m.vertices[static_cast<std::size_t>(t[1])].cast<double>();
    const Eigen::Vector3d c = m.vertices[static_cast<std::size_t>(t[2])].cast<double>();
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    const Eigen::Vector3d q = p - n.dot(p - a) * n;
    const bool inside = (b - a).cross(q - a).dot(n) >= 0 && (c - b).cross(q - b).dot(n) >= 0 &&
                        (a - c).cross(q - c).dot(n) >= 0;
    if (inside) best = std::min(best, (p - q).norm());
    for (auto [u, v] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) {
      const double s = std::clamp((p - u).dot(v - u) / (v - u).squaredNorm(), 0.0, 1.0);
      best = std::min(best, (p - (u + s * (v - u))).norm());
    }
  }
  return best;
}

TEST(Sampling, CountDeterminismAndOnSurface) {
  const auto box = scene::make_box({0.1, 0.2, 0.3});
  const auto a = sample_surface(box, 10000, 3);
  const auto b = sample_surface(box, 10000, 3);
  const auto c = sample_surface(box, 10000, 4);
  ASSERT_EQ(a.points.size(), 10000u);
  ASSERT_EQ(a.normals.size(), 10000u);
  EXPECT_EQ(a.points, b.points);
  EXPECT_NE(a.points, c.points);
  SurfaceDistance surface(box);
  for (const auto& p : a.points) ASSERT_LT(surface.distance(p), 1e-6);
  EXPECT_TRUE(sample_surface(TriangleMesh{}, 100).points.empty());
}

// Uniform by area: each face of a box gets its share of the samples, over many seeds.
TEST(Sampling, UniformByArea) {
  const Eigen::Vector3d h(0.05, 0.2, 0.4);
  const auto box = scene::make_box(h);
  const double total = 8 * (h.x() * h.y() + h.y() * h.z() + h.x() * h.z());
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const auto s = sample_surface(box, 10000, seed);
    int z_faces = 0, x_faces = 0;
    for (const auto& p : s.points) {
      if (std::abs(std::abs(p.z()) - h.z()) < 1e-6) ++z_faces;
      else if (std::abs(std::abs(p.x()) - h.x()) < 1e-6) ++x_faces;
    }
    const double pz = 8 * h.x() * h.y() / total, px = 8 * h.y() * h.z() / total;
    // 5 binomial sigma.
    EXPECT_NEAR(z_faces / 1e4, pz, 5 * std::sqrt(pz * (1 - pz) / 1e4)) << seed;
    EXPECT_NEAR(x_faces / 1e4, px, 5 * std::sqrt(px * (1 - px) / 1e4)) << seed;
  }
}

TEST(SurfaceDistance, ExactAgainstBruteForce) {
  const auto box = scene::make_box({0.5, 0.5, 0.5});
  SurfaceDistance surface(box);
  EXPECT_NEAR(surface.distance({0, 0, 2}), 1.5, 1e-6);
  EXPECT_NEAR(surface.distance({1, 1, 1}), std::sqrt(3.0) * 0.5, 1e-6);
  EXPECT_NEAR(surface.distance({0, 0, 0.3f}), 0.2, 1e-6);  // inside
  const auto sphere = scene::make_sphere(0.3, 2);
  SurfaceDistance sd(sphere);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-0.6f, 0.6f);
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3f p(u(rng), u(rng), u(rng));
    ASSERT_NEAR(sd.distance(p), brute_distance(sphere, p.cast<double>()), 1e-5) << i;
  }
  EXPECT_TRUE(std::isinf(SurfaceDistance(TriangleMesh{}).distance({0, 0, 0})));
}

TEST(Coverage, FullHalfAndOffsetClouds) {
  const auto sphere = scene::make_sphere(0.1, 5);  // convex: outward offsets are exact distances
  const auto gt = sample_surface(sphere, 10000, 1);
  for (std::uint64_t seed = 2; seed < 5; ++seed) {
    // An independent dense cloud on the surface: everything covered, accuracy ~0.
    const auto cloud = sample_surface(sphere, 100000, seed);
    const auto mask = covered_mask(gt.points, cloud.points, 0.005);
    const double cov = std::count(mask.begin(), mask.end(), 1) / 1e4;
    EXPECT_GT(cov, 0.999) << seed;
    // Half of it (x < 0): ~50 % (plus a 5 mm rim).
    std::vector<Eigen::Vector3f> half;
    for (const auto& p : cloud.points) {
      if (p.x() < 0) half.push_back(p);
    }
    const auto hmask = covered_mask(gt.points, half, 0.005);
    const double hcov = std::count(hmask.begin(), hmask.end(), 1) / 1e4;
    EXPECT_NEAR(hcov, 0.5 + 0.005 / 0.2, 0.02) << seed;  // rim: 5 mm band of a 0.2 m-high sphere
    // Offset outwards by 3 mm: accuracy equals the offset; still covered (3 mm < 5 mm).
    std::vector<Eigen::Vector3f> offset;
    for (std::size_t i = 0; i < cloud.points.size(); i += 5) offset.push_back(cloud.points[i] + 0.003f * cloud.normals[i]);
    const Accuracy acc = accuracy(SurfaceDistance(sphere), offset);
    EXPECT_EQ(acc.count, offset.size());
    EXPECT_NEAR(acc.mean_m, 0.003, 2e-6);
    EXPECT_NEAR(acc.p95_m, 0.003, 2e-6);
    EXPECT_NEAR(acc.max_m, 0.003, 2e-6);
    // Offset by 8 mm: nothing within 5 mm.
    std::vector<Eigen::Vector3f> far;
    for (std::size_t i = 0; i < cloud.points.size(); ++i) far.push_back(cloud.points[i] + 0.008f * cloud.normals[i]);
    const auto fmask = covered_mask(gt.points, far, 0.005);
    EXPECT_EQ(std::count(fmask.begin(), fmask.end(), 1), 0);
  }
  const auto none = covered_mask(gt.points, {}, 0.005);
  EXPECT_EQ(std::count(none.begin(), none.end(), 1), 0);
}

// A cube resting on a floor: its bottom face (1/6 of the area) cannot be seen from anywhere.
scene::Scene cube_on_floor() {
  return scene::parse_scene(R"(
workspace: {origin_m: [-1, -1, -0.1], size_m: 2, voxel_m: 0.01}
roi: {center_m: [0.5, 0, 0.1], radius_m: 0.18}
object: {shape: box, size_m: [0.2, 0.2, 0.2], pose: {xyz: [0.5, 0, 0.1]}}
supports: [{name: floor, shape: box, size_m: [2, 2, 0.02], pose: {xyz: [0, 0, -0.01]}}]
robot: {builtin: large_6r}
)", kScenes / "cube_test.yaml");
}

TEST(Scannable, OccludedBottomAndReachability) {
  const auto s = cube_on_floor();
  const auto gt = sample_surface(s.world.object.mesh_world, 6000, 1);
  ScannableSettings settings;
  settings.directions_per_sphere = 200;
  auto r = scannable_mask(gt, s.world, s.setup, settings).value();
  const double frac = std::count(r.mask.begin(), r.mask.end(), 1) / 6000.0;
  EXPECT_NEAR(frac, 5.0 / 6.0, 0.02);
  for (std::size_t i = 0; i < gt.points.size(); ++i) {
    if (gt.points[i].z() < 1e-5f) {
      EXPECT_EQ(r.mask[i], 0) << "bottom point seen";
    }
  }
  EXPECT_GT(r.viewpoints_free, 0);
  EXPECT_LT(r.viewpoints_free, r.viewpoints_total);  // the ones below the floor are out
  // Nothing reachable: nothing scannable.
  auto none = scannable_mask(gt, s.world, s.setup, settings, [](const geometry::Pose&) { return false; }).value();
  EXPECT_EQ(std::count(none.mask.begin(), none.mask.end(), 1), 0);
  EXPECT_EQ(none.viewpoints_reachable, 0);
  // Only viewpoints on the +x side: the -x face is lost too (~4/6).
  auto plus_x = scannable_mask(gt, s.world, s.setup, settings,
                               [](const geometry::Pose& T) { return T.translation().x() > 0.62; })
                    .value();
  const double fx = std::count(plus_x.mask.begin(), plus_x.mask.end(), 1) / 6000.0;
  EXPECT_NEAR(fx, 4.0 / 6.0, 0.03);
  for (std::size_t i = 0; i < gt.points.size(); ++i) {
    if (gt.points[i].x() < 0.4f + 1e-5f) {
      EXPECT_EQ(plus_x.mask[i], 0) << "-x face point seen";
    }
  }
}

TEST(Scannable, InwardWoundMeshIsTurnedOutwards) {
  auto s = cube_on_floor();
  for (auto& t : s.world.object.mesh_world.triangles) std::swap(t[1], t[2]);
  EvaluatorSettings settings;
  settings.samples = 6000;
  settings.scannable.directions_per_sphere = 200;
  const auto ev = Evaluator::create(s, settings);
  ASSERT_TRUE(ev) << ev.error().message;
  const Report r = ev->evaluate({});
  EXPECT_NEAR(r.scannable_fraction, 5.0 / 6.0, 0.02);
}

TEST(Reachability, ArmPosesAndScannableSubset) {
  const auto s = cube_on_floor();  // large_6r at the origin, cube at 0.5 m
  const auto arm = kinematics::ArmModel::builtin("large_6r", geometry::Pose::Identity());
  const auto reach = make_arm_reachability(arm, s.world);
  // A pose the arm takes (FK of a collision-free configuration) is reachable; one 5 m away is not.
  kinematics::Joints q;
  q << 0.3, -0.4, 1.2, 0.2, 0.9, 0.1;
  EXPECT_TRUE(reach(arm.forward(q)));
  geometry::Pose far = arm.forward(q);
  far.translation() += Eigen::Vector3d(5, 0, 0);
  EXPECT_FALSE(reach(far));
  // A pose inside the cube: IK may solve it, the links would hit the cube.
  EXPECT_FALSE(reach(geometry::look_along(Eigen::Vector3d(0.5, 0, 0.1), Eigen::Vector3d(1, 0, 0))));
  // Reachability only removes points from the scannable mask.
  const auto gt = sample_surface(s.world.object.mesh_world, 2000, 1);
  ScannableSettings settings;
  settings.directions_per_sphere = 100;
  const auto all = scannable_mask(gt, s.world, s.setup, settings).value();
  const auto arm_only = scannable_mask(gt, s.world, s.setup, settings, reach).value();
  EXPECT_LE(arm_only.viewpoints_reachable, all.viewpoints_reachable);
  EXPECT_GT(arm_only.viewpoints_reachable, 0);
  for (std::size_t i = 0; i < gt.points.size(); ++i) EXPECT_LE(arm_only.mask[i], all.mask[i]);
}

TEST(Evaluator, BunnySceneReport) {
  const auto s = scene::load_scene(kScenes / "bunny.yaml");
  EvaluatorSettings settings;
  settings.scannable.directions_per_sphere = 150;
  const auto ev = Evaluator::create(s, settings);
  ASSERT_TRUE(ev) << ev.error().message;
  ASSERT_EQ(ev->ground_truth().points.size(), 10000u);
  const auto cloud = sample_surface(s.world.object.mesh_world, 200000, 9);
  const Report full = ev->evaluate(cloud.points);
  EXPECT_GT(full.coverage, 0.995);
  EXPECT_GT(full.scannable_coverage, 0.995);
  EXPECT_LT(full.accuracy.mean_m, 1e-6);
  // The bunny sits on a pedestal: its underside is not scannable, most of it is.
  EXPECT_GT(full.scannable_fraction, 0.6);
  EXPECT_LT(full.scannable_fraction, 0.999);
  // Half the bunny (by x): coverage ~half.
  const float mid = s.world.object.mesh_world.bounds().center().x();
  std::vector<Eigen::Vector3f> half;
  for (const auto& p : cloud.points) {
    if (p.x() < mid) half.push_back(p);
  }
  const Report h = ev->evaluate(half);
  EXPECT_GT(h.coverage, 0.3);
  EXPECT_LT(h.coverage, 0.7);
  // the report's per-point mask is the one the coverage counts (what --write-missed writes)
  ASSERT_EQ(h.covered.size(), ev->ground_truth().points.size());
  EXPECT_EQ(h.covered, covered_mask(ev->ground_truth().points, half, settings.coverage_radius_m));
  EXPECT_EQ(static_cast<double>(std::count(h.covered.begin(), h.covered.end(), 1)) / h.covered.size(), h.coverage);
  const Report empty = ev->evaluate({});
  EXPECT_EQ(empty.coverage, 0.0);
  EXPECT_EQ(empty.accuracy.count, 0u);
}

// A model moved as a whole (the arm's calibration error at the first scan) scores low in the world
// frame; registered to the object it scores as before, and the alignment recovers the motion.
TEST(Evaluator, RegistrationRecoversAWholeModelOffset) {
  const auto s = scene::load_scene(kScenes / "bunny.yaml");
  EvaluatorSettings settings;
  settings.compute_scannable = false;
  const auto ev = Evaluator::create(s, settings);
  ASSERT_TRUE(ev) << ev.error().message;
  const auto cloud = sample_surface(s.world.object.mesh_world, 50000, 9);
  geometry::Pose off = geometry::Pose::Identity();
  const Eigen::Vector3d c = s.world.object.mesh_world.bounds().center().cast<double>();
  off.translate(Eigen::Vector3d(0.005, -0.004, 0.003));  // 7.1 mm
  off.translate(c);
  off.rotate(Eigen::AngleAxisd(0.01, Eigen::Vector3d(0.3, 1, 0.2).normalized()));  // 0.57 degrees about the centre
  off.translate(-c);
  std::vector<Eigen::Vector3f> moved;
  for (const auto& p : cloud.points) moved.push_back((off * p.cast<double>()).cast<float>());
  const Report raw = ev->evaluate(moved);
  const auto [alignment, registered] = ev->evaluate_registered(moved);
  EXPECT_LT(raw.coverage, 0.9);  // 0.78: surfaces along the offset stay within 5 mm
  EXPECT_GT(registered.coverage, 0.995);
  EXPECT_LT(registered.accuracy.mean_m, 2e-4);
  const geometry::Pose residual = alignment.T_truth_model * off;
  EXPECT_LT(residual.translation().norm(), 5e-4);
  EXPECT_LT(Eigen::AngleAxisd(residual.linear()).angle(), 2e-3);
  EXPECT_NEAR(alignment.rotation_rad, 0.01, 2e-3);
  // Already in place: it stays there.
  const Alignment none = align_to_surface(SurfaceDistance(s.world.object.mesh_world), cloud.points);
  EXPECT_LT(none.translation_m, 1e-4);
}

// Beneath the object: under the chair's seat, between the legs (the paper's Figure 4), but not
// in front of the seat, beside it, or above it.
TEST(Evaluator, BeneathTheChairSeatOnly) {
  const auto s = scene::load_scene(kScenes / "chair.yaml");
  const auto& chair = s.world.object.mesh_world;  // seat x 1.23 .. 1.67, y -0.22 .. 0.22, z 0.41 .. 0.45
  const std::vector<Eigen::Vector3d> points = {
      {1.45, 0.0, 0.15},
      {1.25, 0.10, 0.12},   // 2 cm inside the front edge
      {1.45, 0.0, 0.43},    // inside the seat: its top is above
      {1.20, 0.0, 0.15},    // 3 cm in front of it
      {1.45, -0.25, 0.15},  // beside it
      {1.45, 0.0, 0.46},    // above the seat, in front of the backrest
      {1.64, 0.0, 0.60},    // under the backrest's lower face (z 0.63)
      {1.64, 0.0, 0.90},    // above the whole chair
  };
  EXPECT_EQ(beneath(chair, points).value(), (std::vector<std::uint8_t>{1, 1, 1, 0, 0, 0, 1, 0}));
}

// A mesh the ray caster refuses is an error naming the mesh, never a mask computed without it.
TEST(Evaluator, AMeshTheRayCasterRefusesIsAnError) {
  auto s = cube_on_floor();
  geometry::TriangleMesh broken = s.world.object.mesh_world;
  broken.vertices[0].x() = std::numeric_limits<float>::quiet_NaN();
  const std::vector<Eigen::Vector3d> points = {{0.5, 0.0, -0.5}};
  const auto under = beneath(broken, points);
  ASSERT_FALSE(under.has_value());
  EXPECT_NE(under.error().message.find("beneath: mesh has a non-finite vertex"), std::string::npos)
      << under.error().message;

  const auto gt = sample_surface(s.world.object.mesh_world, 100, 1);
  ScannableSettings settings;
  settings.directions_per_sphere = 20;
  auto world = s.world;
  scene::Body bad_obstacle;
  bad_obstacle.mesh_world = s.world.object.mesh_world;
  bad_obstacle.mesh_world.triangles[0][0] = static_cast<int>(bad_obstacle.mesh_world.vertices.size());
  world.obstacles.push_back(bad_obstacle);
  const auto r = scannable_mask(gt, world, s.setup, settings);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("obstacle " + std::to_string(world.obstacles.size() - 1) +
                                   "'s mesh for the scannable surface: mesh has a triangle index out of range"),
            std::string::npos)
      << r.error().message;
  world.object.mesh_world = broken;
  world.obstacles.pop_back();
  const auto r2 = scannable_mask(gt, world, s.setup, settings);
  ASSERT_FALSE(r2.has_value());
  EXPECT_NE(r2.error().message.find("object's mesh for the scannable surface"), std::string::npos) << r2.error().message;

  // The evaluator says so as a value (it has no mask without the mesh); asked for no mask, it is made.
  scene::Scene with_bad = s;
  with_bad.world.obstacles.push_back(bad_obstacle);
  EvaluatorSettings es;
  es.samples = 100;
  es.scannable.directions_per_sphere = 20;
  const auto refused = Evaluator::create(with_bad, es);
  ASSERT_FALSE(refused.has_value());
  EXPECT_EQ(refused.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(refused.error().message.find("obstacle " + std::to_string(with_bad.world.obstacles.size() - 1) +
                                         "'s mesh for the scannable surface: mesh has a triangle index out of range"),
            std::string::npos)
      << refused.error().message;
  es.compute_scannable = false;
  const auto unmasked = Evaluator::create(with_bad, es);
  ASSERT_TRUE(unmasked.has_value()) << unmasked.error().message;
  EXPECT_EQ(unmasked->scannable().size(), 100u);
}

// The surface facing down that a view can see (the chair seat's underside, the stretcher's and the
// backrest's lower faces; not the leg ends on the floor): covered by the whole chair, and barely once
// the seat's underside (z = 0.41) is left out.
TEST(Evaluator, ChairUndersideCoverage) {
  const auto s = scene::load_scene(kScenes / "chair.yaml");
  EvaluatorSettings settings;
  settings.samples = 4000;
  settings.scannable.directions_per_sphere = 100;
  const auto ev = Evaluator::create(s, settings);
  ASSERT_TRUE(ev) << ev.error().message;
  const auto cloud = sample_surface(s.world.object.mesh_world, 200000, 9);
  const Report full = ev->evaluate(cloud.points);
  std::printf("chair: %d scannable points face down of %d\n", full.underside_points, full.ground_truth_points);
  EXPECT_GT(full.underside_points, 200);  // the seat's underside alone is ~17 % of the surface
  EXPECT_GT(full.underside_coverage, 0.99);
  std::vector<Eigen::Vector3f> no_underside;
  for (const auto& p : cloud.points)
    if (std::abs(p.z() - 0.41f) > 0.004f) no_underside.push_back(p);
  const Report r = ev->evaluate(no_underside);
  EXPECT_LT(r.underside_coverage, 0.2);
  EXPECT_GT(r.coverage, 0.7);
}

}  // namespace
}  // namespace vantage::evaluator
