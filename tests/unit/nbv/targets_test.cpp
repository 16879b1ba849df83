// Targets from range discontinuities and their normals, on an exactly ray-cast scene: a box on
// a floor, scanned from one side. The hidden side face and the floor behind the box are unseen.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "vantage/map/occupancy_map.hpp"
#include "vantage/nbv/normals.hpp"
#include "vantage/nbv/targets.hpp"
#include "box_scene.hpp"

namespace vantage::nbv {
namespace {

using namespace testing;

struct Fixture : ::testing::Test {
  sensor_model::SensorSpec spec = [] {
    sensor_model::SensorSpec s;
    s.width = s.height = 160;
    return s;
  }();
  sensor_model::RayTable rays{spec};
  Eigen::AlignedBox3d roi{Eigen::Vector3d(-0.3, -0.3, -0.05), Eigen::Vector3d(0.3, 0.3, 0.4)};
  Eigen::Vector3d origin{-0.7, 0.05, 0.55};
};

TEST_F(Fixture, TargetsLieOnOcclusionLinesNextToTheSeenSurface) {
  const auto img = scan(origin, rays, 1);
  TargetSettings ts;
  ExtractionStats st;
  auto targets = extract_targets(img, rays, img.T_world_sensor, roi, ts, &st);
  ASSERT_TRUE(targets.has_value());
  EXPECT_GT(st.discontinuities, 100U);
  int near = 0, far = 0;
  for (const Target& t : *targets) {
    EXPECT_TRUE(roi.contains(t.position_m));
    const double off = (t.position_m - t.surface_m).norm();
    EXPECT_LE(off, ts.offset_m + 1e-9);
    // on the occlusion line
    const Eigen::Vector3d line = (t.other_end_m - t.surface_m).normalized();
    EXPECT_NEAR((t.position_m - t.surface_m).normalized().dot(line), 1.0, 1e-9);
    if (t.kind == TargetKind::kNearEdge) {
      ++near;
      // P_b1 is on the box, at its silhouette: within a pixel footprint of an edge
      EXPECT_LT(dist_to_box_surface(t.surface_m), 1e-6);
      const Eigen::Vector3d q = t.surface_m;
      int on_faces = 0;
      for (int a = 0; a < 3; ++a)
        on_faces += std::fabs(q[a] - kBox.min()[a]) < 0.02 || std::fabs(q[a] - kBox.max()[a]) < 0.02;
      EXPECT_GE(on_faces, 2) << q.transpose();
    } else {
      ++far;
      // P_b2 is on the floor behind the box (the box itself never occludes its own faces here)
      EXPECT_NEAR(t.surface_m.z(), 0.0, 1e-6);
      EXPECT_GT(t.surface_m.x(), -0.1);
    }
  }
  EXPECT_GT(near, 50);
  EXPECT_GT(far, 50);
  EXPECT_EQ(static_cast<std::size_t>(near + far) + st.outside_roi, 2 * st.discontinuities);
}

TEST_F(Fixture, NormalsFaceTheUnseenSideConsistently) {
  const auto img = scan(origin, rays, 1);
  TargetSet set(TargetSettings{}, roi);
  auto st = set.add_scan(img, rays, img.T_world_sensor);
  ASSERT_TRUE(st.has_value());
  EXPECT_GT(st->added, 20U);
  EXPECT_GT(st->duplicates, 0U);
  const PointIndex model(hits(img, rays));
  auto stats = estimate_normals(set.mutable_targets(), model, NormalSettings{});
  EXPECT_GT(stats.pca, set.size() * 9 / 10);
  int far_checked = 0, edge_checked = 0;
  for (const Target& t : set.targets()) {
    ASSERT_NEAR(t.normal.norm(), 1.0, 1e-9);
    if (!t.normal_from_pca) continue;
    if (t.kind == TargetKind::kFarSide && dist_to_box_surface(t.position_m) > 0.04) {
      // the floor: straight up
      EXPECT_GT(t.normal.z(), std::cos(10.0 * std::numbers::pi / 180.0)) << t.normal.transpose();
      ++far_checked;
    }
    if (t.kind == TargetKind::kNearEdge && t.surface_m.z() > 0.19 && t.surface_m.x() > 0.09 &&
        std::fabs(t.surface_m.y()) < 0.07) {
      // the far top edge of the box: the fitted plane leans over the hidden face x = +0.1, the
      // normal points up and out of that face, never into the box
      EXPECT_GT(t.normal.z(), 0.0) << t.normal.transpose();
      EXPECT_GT(t.normal.x(), 0.05) << t.normal.transpose();
      ++edge_checked;
    }
  }
  EXPECT_GT(far_checked, 5);
  EXPECT_GT(edge_checked, 3);
}

TEST_F(Fixture, ASecondScanRemovesTheTargetsItSees) {
  const auto img1 = scan(origin, rays, 1);
  TargetSet set(TargetSettings{}, roi);
  ASSERT_TRUE(set.add_scan(img1, rays, img1.T_world_sensor).has_value());
  const std::size_t before = set.size();
  // from the opposite side the floor behind the box and its far side become visible
  const auto img2 = scan(Eigen::Vector3d(0.7, -0.05, 0.55), rays, 2);
  auto st = set.add_scan(img2, rays, img2.T_world_sensor);
  ASSERT_TRUE(st.has_value());
  EXPECT_GT(st->removed_seen, before / 4);
  // nothing kept is within seen_radius of a hit of scan 2 unless it came from scan 2
  const auto h2 = hits(img2, rays);
  for (const Target& t : set.targets()) {
    if (t.scan_sequence != 1) continue;
    for (const auto& h : h2) ASSERT_GT((h.cast<double>() - t.position_m).norm(), set.settings().seen_radius_m);
  }
}

TEST_F(Fixture, PruneResolvedDropsTargetsWithNoUnknownAround) {
  const auto img = scan(origin, rays, 1);
  TargetSet set(TargetSettings{}, roi);
  ASSERT_TRUE(set.add_scan(img, rays, img.T_world_sensor).has_value());
  const std::size_t n = set.size();
  map::GridSpec grid;
  grid.origin_m = Eigen::Vector3d(-0.64, -0.64, -0.32);
  grid.dims = Eigen::Vector3i(128, 128, 128);
  map::OccupancyMap unknown_map(grid);  // all unknown
  EXPECT_EQ(set.prune_resolved(unknown_map), 0U);
  EXPECT_EQ(set.size(), n);
  map::OccupancyMap known(grid);
  for (std::uint32_t i = 0; i < known.spec().voxel_count(); ++i) known.set_state(i, map::Occupancy::kFree);
  // one target keeps an unknown neighbour
  const Eigen::Vector3i k = known.spec().key_at(set.targets().front().position_m) + Eigen::Vector3i(1, 0, 0);
  known.set_state(known.spec().index(k), map::Occupancy::kUnknown);
  EXPECT_GE(set.prune_resolved(known), n - 5);
  ASSERT_GE(set.size(), 1U);
}

// Hand-placed targets against one exactly ray-cast scan: the scan's evidence on each, by case.
TEST_F(Fixture, AScanThatShouldHaveSeenATargetRemovesItOrCountsAMiss) {
  const Eigen::Vector3d face(-0.1, 0.0, 0.1);  // on the box's face towards the sensor
  auto place = [&](std::uint64_t id, const Eigen::Vector3d& p, const Eigen::Vector3d& normal) {
    Target t;
    t.id = 1000 + id;  // clear of the ids the set gives its own
    t.position_m = t.surface_m = t.other_end_m = p;
    t.normal = normal.normalized();
    return t;
  };
  auto facing = [&](const Eigen::Vector3d& p) { return Eigen::Vector3d(origin - p); };
  const Eigen::Vector3d seen_through(-0.25, 0.05, 0.15);  // free space, the ray goes on to the box
  const Eigen::Vector3d behind_face = face + 0.015 * (face - origin).normalized();  // 15 mm inside the box
  const Eigen::Vector3d occluded(0.15, 0.05, 0.02);  // floor behind the box, 0.35 m behind its face
  for (int max_misses : {2, 0}) {
    TargetSettings ts;
    ts.max_misses = max_misses;
    TargetSet set(ts, roi);
    auto& ts_ = set.mutable_targets();
    ts_.push_back(place(1, seen_through, facing(seen_through)));
    ts_.push_back(place(2, behind_face, facing(behind_face)));
    ts_.push_back(place(3, occluded, Eigen::Vector3d::UnitZ()));
    ts_.push_back(place(4, Eigen::Vector3d(-0.25, 0.0, 0.15), Eigen::Vector3d::UnitX()));  // faces away
    ts_.push_back(place(5, Eigen::Vector3d(0.0, 0.29, 0.35), facing(Eigen::Vector3d(0.0, 0.29, 0.35))));  // outside the FOV
    ts_.push_back(place(6, Eigen::Vector3d(-0.25, -0.05, 0.15), Eigen::Vector3d::UnitX()));
    ts_.back().normal.setZero();  // not searched yet
    auto ids = [&] {
      std::vector<std::uint64_t> out;
      for (const Target& t : set.targets())
        if (t.id > 1000) out.push_back(t.id - 1000);
      return out;
    };
    const auto img1 = scan(origin, rays, 1);
    auto st = set.add_scan(img1, rays, img1.T_world_sensor);
    ASSERT_TRUE(st.has_value());
    EXPECT_EQ(st->removed_seen, 0U);
    EXPECT_EQ(st->in_view, 3U);
    EXPECT_EQ(st->seen_through, 1U);
    EXPECT_EQ(st->missed, 1U);
    EXPECT_EQ(st->removed_missed, 0U);
    EXPECT_EQ(ids(), (std::vector<std::uint64_t>{2, 3, 4, 5, 6}));
    EXPECT_EQ(set.targets()[0].misses, 1);  // the one behind the face
    // the same view again: the target behind the face is missed a second time
    const auto img2 = scan(origin + Eigen::Vector3d(0.0, 0.01, 0.0), rays, 2);
    st = set.add_scan(img2, rays, img2.T_world_sensor);
    ASSERT_TRUE(st.has_value());
    EXPECT_EQ(st->in_view, 2U);
    EXPECT_EQ(st->missed, 1U);
    if (max_misses == 2) {
      EXPECT_EQ(st->removed_missed, 1U);
      EXPECT_EQ(ids(), (std::vector<std::uint64_t>{3, 4, 5, 6}));
    } else {
      EXPECT_EQ(st->removed_missed, 0U);
      EXPECT_EQ(ids(), (std::vector<std::uint64_t>{2, 3, 4, 5, 6}));
    }
  }
}

TEST_F(Fixture, BadImageOrPoseIsRejectedWithAReason) {
  auto img = scan(origin, rays, 1);
  img.T_world_sensor.translation().x() = std::numeric_limits<double>::quiet_NaN();
  auto r = extract_targets(img, rays, img.T_world_sensor, roi, TargetSettings{});
  ASSERT_FALSE(r.has_value());
  EXPECT_FALSE(r.error().message.empty());
  img = scan(origin, rays, 1);
  img.ranges_m.pop_back();
  EXPECT_FALSE(extract_targets(img, rays, img.T_world_sensor, roi, TargetSettings{}).has_value());
}

}  // namespace
}  // namespace vantage::nbv
