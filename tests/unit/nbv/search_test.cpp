// The paper's search against independent computations: caps of single targets, orientation cones,
// the brute-force reference with occlusion, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <numeric>
#include <set>

#include "vantage/nbv/search.hpp"

namespace vantage::nbv {
namespace {

constexpr double kPi = 3.14159265358979323846;
const Eigen::Vector3d kCenter(0.1, -0.05, 0.3);

Eigen::Vector3d random_unit(std::mt19937& rng) {
  std::normal_distribution<double> g;
  Eigen::Vector3d v(g(rng), g(rng), g(rng));
  return v.normalized();
}

// Expected cap, computed from first principles: the cell centre's spherical coordinates, the angle
// between (p - x) and n by acos, the distance by norm. Returns cells and how many were within
// `eps` of the cone boundary (where either answer is acceptable).
struct Expected {
  std::set<std::uint32_t> cells;
  std::set<std::uint32_t> borderline;
};
Expected expected_cap(const ViewpointSpace& space, const SearchTarget& t, int sphere, const SearchSettings& s) {
  Expected e;
  const double r = space.settings().radii_m[static_cast<std::size_t>(sphere)];
  for (int i = 0; i < space.n_theta(); ++i) {
    for (int j = 0; j < space.n_phi(); ++j) {
      const double th = kPi * (i + 0.5) / space.n_theta(), ph = 2 * kPi * (j + 0.5) / space.n_phi();
      const Eigen::Vector3d p = kCenter + r * Eigen::Vector3d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
      const Eigen::Vector3d v = p - t.position_m;
      const double angle = std::acos(std::clamp(v.normalized().dot(t.normal), -1.0, 1.0));
      const double dist = v.norm();
      const auto cellid = static_cast<std::uint32_t>((sphere * space.n_theta() + i) * space.n_phi() + j);
      const bool in_range = dist >= s.min_range_m && dist <= s.max_range_m;
      if (std::fabs(angle - s.breakdown_angle_rad) < 1e-9 || std::fabs(dist - s.min_range_m) < 1e-12 ||
          std::fabs(dist - s.max_range_m) < 1e-12)
        e.borderline.insert(cellid);
      if (angle <= s.breakdown_angle_rad && in_range) e.cells.insert(cellid);
    }
  }
  return e;
}

TEST(NbvCap, SingleTargetCapMatchesIndependentComputationOnEverySphere) {
  ViewpointSpaceSettings vs;  // the full 4 x 32 x 32 position grid
  ViewpointSpace space(kCenter, vs);
  SearchSettings ss;
  ss.min_range_m = 0.2;  // cuts some caps where targets sit near a sphere
  NbvSearch search(space, ss);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> off(-0.15, 0.15);
  int checked = 0;
  for (int trial = 0; trial < 300; ++trial) {
    SearchTarget t;
    t.position_m = kCenter + (trial < 6 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(off(rng), off(rng), off(rng)));
    // the first trials use the poles and axes as normals: the awkward cases of a lat-long grid
    const Eigen::Vector3d axes[6] = {Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
                                     -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY()};
    t.normal = trial < 12 ? axes[trial % 6] : random_unit(rng);
    for (int s = 0; s < space.sphere_count(); ++s) {
      const auto got = search.cap_positions(t, s);
      const auto exp = expected_cap(space, t, s, ss);
      std::set<std::uint32_t> got_set(got.begin(), got.end());
      for (auto c : got_set) {
        if (!exp.cells.count(c)) {
          EXPECT_TRUE(exp.borderline.count(c)) << "extra " << c << " trial " << trial << " sphere " << s;
        }
      }
      for (auto c : exp.cells) {
        if (!got_set.count(c)) {
          EXPECT_TRUE(exp.borderline.count(c)) << "missing " << c << " trial " << trial << " sphere " << s;
        }
      }
      EXPECT_FALSE(exp.cells.empty());
      ++checked;
    }
  }
  EXPECT_EQ(checked, 300 * 4);
}

// With one target and no occlusion, run() must give count 1 exactly at the viewpoints whose
// position is in the cap and whose axis has the target within half the field of view.
TEST(NbvSearch, SingleTargetCountsAreCapTimesOrientationCone) {
  ViewpointSpaceSettings vs;
  vs.orientation_theta_cells = 24;
  vs.orientation_phi_cells = 40;
  ViewpointSpace space(kCenter, vs);
  SearchSettings ss;
  ss.threads = 2;
  NbvSearch search(space, ss);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> off(-0.1, 0.1);
  std::vector<std::uint32_t> counts;
  for (int trial = 0; trial < 8; ++trial) {
    SearchTarget t{kCenter + Eigen::Vector3d(off(rng), off(rng), off(rng)), random_unit(rng)};
    auto stats = search.run(std::span(&t, 1), nullptr, counts);
    ASSERT_TRUE(stats.has_value());
    std::size_t mismatches = 0, expected_total = 0;
    for (int s = 0; s < space.sphere_count(); ++s) {
      const auto cap = expected_cap(space, t, s, ss);
      for (std::uint32_t pos = static_cast<std::uint32_t>(s) * space.n_theta() * space.n_phi();
           pos < static_cast<std::uint32_t>(s + 1) * space.n_theta() * space.n_phi(); ++pos) {
        const Eigen::Vector3d p = space.position(pos);
        const Eigen::Vector3d to_target = (t.position_m - p).normalized();
        for (std::uint32_t o = 0; o < space.orientation_count(); ++o) {
          const double angle = std::acos(std::clamp(space.axis(o).dot(to_target), -1.0, 1.0));
          const bool want = cap.cells.count(pos) && angle <= ss.fov_rad / 2;
          const bool border = cap.borderline.count(pos) || std::fabs(angle - ss.fov_rad / 2) < 1e-6;
          expected_total += want;
          const std::uint32_t got = counts[std::size_t{pos} * space.orientation_count() + o];
          if ((got == 1) != want && !border) ++mismatches;
          ASSERT_LE(got, 1U);
        }
      }
    }
    EXPECT_EQ(mismatches, 0U) << "trial " << trial;
    EXPECT_EQ(stats->increments, std::accumulate(counts.begin(), counts.end(), std::uint64_t{0}));
    EXPECT_NEAR(static_cast<double>(stats->increments), static_cast<double>(expected_total), 2.0);
  }
}

// A synthetic map: free everywhere, an occupied ball (the object) and a wall (an obstacle), and
// an unknown slab. Targets on the ball's surface with outward normals.
struct World {
  map::GridSpec spec;
  std::vector<std::uint8_t> states;
  std::vector<SearchTarget> targets;
};
World make_world(int n_targets, std::uint32_t seed) {
  World w;
  w.spec.origin_m = Eigen::Vector3d(-0.64, -0.64, -0.34);
  w.spec.dims = Eigen::Vector3i(128, 128, 128);
  w.spec.voxel_m = 0.01;
  w.states.assign(w.spec.voxel_count(), static_cast<std::uint8_t>(map::Occupancy::kFree));
  const double ball_r = 0.08;
  for (int z = 0; z < 128; ++z)
    for (int y = 0; y < 128; ++y)
      for (int x = 0; x < 128; ++x) {
        const Eigen::Vector3i k(x, y, z);
        const Eigen::Vector3d c = w.spec.center(k);
        auto& s = w.states[w.spec.index(k)];
        if ((c - kCenter).norm() < ball_r) s = static_cast<std::uint8_t>(map::Occupancy::kOccupied);
        if (c.x() > 0.35 && c.x() < 0.38 && c.z() < 0.5) s = static_cast<std::uint8_t>(map::Occupancy::kOccupied);
        if (c.y() < -0.45) s = static_cast<std::uint8_t>(map::Occupancy::kUnknown);
      }
  std::mt19937 rng(seed);
  for (int i = 0; i < n_targets; ++i) {
    const Eigen::Vector3d n = random_unit(rng);
    w.targets.push_back({kCenter + n * (ball_r + 0.005), (n + 0.3 * random_unit(rng)).normalized()});
  }
  return w;
}

TEST(NbvSearch, FastCountsEqualBruteForceWithOcclusion) {
  ViewpointSpaceSettings vs;
  vs.radii_m = {0.25, 0.4};
  vs.position_theta_cells = vs.position_phi_cells = 16;
  vs.orientation_theta_cells = vs.orientation_phi_cells = 16;
  ViewpointSpace space(kCenter, vs);
  for (bool unknown_blocks : {false, true}) {
    for (std::uint32_t seed = 1; seed <= 3; ++seed) {
      World w = make_world(40, seed);
      SearchSettings ss;
      ss.occlusion.unknown_blocks = unknown_blocks;
      ss.threads = 2;
      NbvSearch search(space, ss);
      OcclusionGrid grid(w.spec, w.states, unknown_blocks);
      ReferenceOcclusion ref(w.spec, w.states, unknown_blocks);
      std::vector<std::uint32_t> counts;
      auto stats = search.run(w.targets, &grid, counts);
      ASSERT_TRUE(stats.has_value());
      EXPECT_GT(stats->occluded, 0U);
      std::vector<std::uint32_t> all(space.size());
      std::iota(all.begin(), all.end(), 0U);
      const auto bf = search.brute_force(w.targets, all, [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
        return ref.blocked(a, b);
      });
      std::size_t differ = 0, seen = 0;
      for (std::size_t v = 0; v < all.size(); ++v) {
        differ += counts[v] != bf[v];
        seen += bf[v] > 0;
      }
      EXPECT_GT(seen, 1000U);
      // the walks differ only where a ray passes exactly through a voxel edge or corner
      EXPECT_LE(differ, all.size() / 5000) << "unknown_blocks " << unknown_blocks << " seed " << seed;
    }
  }
}

TEST(NbvOcclusion, BrickWalkAgreesWithVoxelWalk) {
  World w = make_world(0, 1);
  for (bool unknown_blocks : {false, true}) {
    OcclusionGrid grid(w.spec, w.states, unknown_blocks);
    ReferenceOcclusion ref(w.spec, w.states, unknown_blocks);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-0.8, 0.8);
    int differ = 0, blocked = 0;
    for (int i = 0; i < 20000; ++i) {
      const Eigen::Vector3d a = kCenter + Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.5;
      const Eigen::Vector3d b = kCenter + Eigen::Vector3d(u(rng), u(rng), u(rng));
      const bool g = grid.blocked(a, b), r = ref.blocked(a, b);
      differ += g != r;
      blocked += r;
    }
    EXPECT_GT(blocked, 1000);
    EXPECT_LT(blocked, 19000);
    EXPECT_EQ(differ, 0);
    // nearly axis-parallel rays (a component of 1e-12 .. 1e-6) must terminate and agree too
    for (int i = 0; i < 3000; ++i) {
      const Eigen::Vector3d a = kCenter + Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.5;
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d[i % 3] = (i % 2 ? 1.0 : -1.0) * 0.9;
      d[(i + 1) % 3] = std::pow(10.0, -6.0 - (i % 7)) * (i % 5 ? 1 : -1);
      differ += grid.blocked(a, a + d) != ref.blocked(a, a + d);
    }
    EXPECT_LE(differ, 3);
  }
}

TEST(NbvSearch, NonFiniteTargetGetsStatusAndReason) {
  ViewpointSpaceSettings vs;
  vs.position_theta_cells = vs.position_phi_cells = 8;
  ViewpointSpace space(kCenter, vs);
  NbvSearch search(space, SearchSettings{});
  std::vector<SearchTarget> targets(3, SearchTarget{kCenter, Eigen::Vector3d::UnitZ()});
  targets[1].position_m.y() = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::uint32_t> counts;
  auto r = search.run(targets, nullptr, counts);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message.find("target 1"), std::string::npos) << r.error().message;
  targets[1].position_m = kCenter;
  targets[2].normal = Eigen::Vector3d::Zero();
  r = search.run(targets, nullptr, counts);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("target 2"), std::string::npos);
  targets[2].normal = Eigen::Vector3d(std::numeric_limits<double>::infinity(), 0, 0);
  EXPECT_FALSE(search.run(targets, nullptr, counts).has_value());
}

TEST(NbvSpace, IndexRoundTripAndBadSettings) {
  ViewpointSpaceSettings vs;
  ViewpointSpace space(kCenter, vs);
  EXPECT_EQ(space.size(), 4ULL * 32 * 32 * 32 * 32);
  std::mt19937 rng(5);
  for (int i = 0; i < 1000; ++i) {
    const auto v = static_cast<std::uint32_t>(rng() % space.size());
    EXPECT_EQ(space.index(space.cell(v)), v);
    const auto pose = space.pose(v);
    EXPECT_NEAR((pose.translation() - space.position(v / space.orientation_count())).norm(), 0.0, 1e-12);
    EXPECT_NEAR((pose.linear().col(2) - space.axis(v % space.orientation_count())).norm(), 0.0, 1e-9);
  }
  vs.radii_m = {0.3, -1.0};
  EXPECT_THROW(ViewpointSpace(kCenter, vs), ConfigError);
  vs.radii_m = {0.3};
  vs.position_phi_cells = 0;
  EXPECT_THROW(ViewpointSpace(kCenter, vs), ConfigError);
}

}  // namespace
}  // namespace vantage::nbv
