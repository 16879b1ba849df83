// Targets from range discontinuities and silhouettes and their normals, on exactly ray-cast
// scenes: a box on a floor, scanned from one side (the hidden side face and the floor behind the
// box are unseen), and a sphere alone in empty space.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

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
  ts.silhouette_targets = true;  // the floor's far end meets empty space: outside the ROI
  ExtractionStats st;
  auto targets = extract_targets(img, rays, img.T_world_sensor, roi, ts, &st);
  ASSERT_TRUE(targets.has_value());
  EXPECT_GT(st.discontinuities, 100U);
  EXPECT_GT(st.silhouettes, 0U);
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
  EXPECT_EQ(static_cast<std::size_t>(near + far) + st.outside_roi, 2 * st.discontinuities + st.silhouettes);
}

// The paper's rule alone, as extract_targets had it before silhouettes: the reference the jump
// targets are checked against.
std::vector<Target> jump_targets(const sensor_model::RangeImage& image, const sensor_model::RayTable& rays,
                                 const Eigen::AlignedBox3d& roi, const TargetSettings& s) {
  std::vector<Target> out;
  const auto& T = image.T_world_sensor;
  auto point = [&](int i, float r) { return Eigen::Vector3d(T * (rays.dir(i).cast<double>() * static_cast<double>(r))); };
  auto consider = [&](int ia, int ib) {
    const float ra = image.ranges_m[static_cast<std::size_t>(ia)], rb = image.ranges_m[static_cast<std::size_t>(ib)];
    if (!std::isfinite(ra) || !std::isfinite(rb) || !rays.in_cone(ia) || !rays.in_cone(ib)) return;
    if (!(std::fabs(static_cast<double>(ra) - rb) > std::max(s.min_jump_m, s.relative_jump * std::min(ra, rb)))) return;
    const Eigen::Vector3d p1 = ra < rb ? point(ia, ra) : point(ib, rb), p2 = ra < rb ? point(ib, rb) : point(ia, ra);
    const double len = (p2 - p1).norm();
    const Eigen::Vector3d dir = (p2 - p1) / len;
    const double off = std::min(s.offset_m, s.max_offset_fraction * len);
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(p1 + off * dir), Eigen::Vector3d(p2 - off * dir)}) {
      Target t;
      t.position_m = p;
      if (roi.contains(p)) out.push_back(t);
    }
  };
  const int w = image.spec.width, h = image.spec.height;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      if (u + 1 < w) consider(v * w + u, v * w + u + 1);
      if (v + 1 < h) consider(v * w + u, (v + 1) * w + u);
    }
  return out;
}

std::size_t no_returns(const sensor_model::RangeImage& image, const sensor_model::RayTable& rays) {
  std::size_t n = 0;
  for (int i = 0; i < rays.size(); ++i) n += rays.in_cone(i) && image.ranges_m[static_cast<std::size_t>(i)] > 1e9f;
  return n;
}

TEST_F(Fixture, WithoutEmptyPixelsTheTargetsAreTheJumpRulesAlone) {
  // steeply down at the box: every ray in the cone ends on the box or the floor
  const auto img = scan(Eigen::Vector3d(-0.45, 0.05, 0.9), rays, 1);
  ASSERT_EQ(no_returns(img, rays), 0U);
  TargetSettings on;
  on.silhouette_targets = true;
  ExtractionStats st;
  auto got = extract_targets(img, rays, img.T_world_sensor, roi, on, &st);
  ASSERT_TRUE(got.has_value());
  const auto want = jump_targets(img, rays, roi, TargetSettings{});
  EXPECT_EQ(st.silhouettes, 0U);
  ASSERT_GT(want.size(), 50U);
  ASSERT_EQ(got->size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_LT(((*got)[i].position_m - want[i].position_m).norm(), 1e-12) << i;
  // from the side, rays over the box reach past max range; with silhouettes off: the jump rule's again
  const auto side = scan(origin, rays, 2);
  ASSERT_GT(no_returns(side, rays), 0U);
  TargetSettings off;
  off.silhouette_targets = false;
  got = extract_targets(side, rays, side.T_world_sensor, roi, off, &st);
  ASSERT_TRUE(got.has_value());
  const auto want_side = jump_targets(side, rays, roi, off);
  ASSERT_EQ(got->size(), want_side.size());
  for (std::size_t i = 0; i < want_side.size(); ++i)
    EXPECT_LT(((*got)[i].position_m - want_side[i].position_m).norm(), 1e-12) << i;
}

// A sphere alone in empty space, exactly ray-cast; with a breakdown angle, surface seen more
// obliquely returns NaN, as the simulated sensor's does.
constexpr double kSphereR = 0.08;
const Eigen::Vector3d kSphereC(0.0, 0.0, 0.1);

sensor_model::RangeImage sphere_scan(const Eigen::Vector3d& o, const sensor_model::RayTable& rays, double breakdown_rad) {
  sensor_model::RangeImage img;
  img.sequence = 1;
  img.spec = rays.spec();
  img.T_world_sensor = geometry::look_along(o, kSphereC - o, 0.0);
  img.ranges_m.assign(static_cast<std::size_t>(rays.size()), std::numeric_limits<float>::quiet_NaN());
  for (int i = 0; i < rays.size(); ++i) {
    if (!rays.in_cone(i)) continue;
    const Eigen::Vector3d d = img.T_world_sensor.linear() * rays.dir(i).cast<double>();
    const Eigen::Vector3d oc = o - kSphereC;
    const double b = oc.dot(d), disc = b * b - (oc.squaredNorm() - kSphereR * kSphereR);
    float& r = img.ranges_m[static_cast<std::size_t>(i)];
    if (disc < 0.0) {
      r = std::numeric_limits<float>::infinity();
      continue;
    }
    const double t = -b - std::sqrt(disc);
    const Eigen::Vector3d n = (o + t * d - kSphereC) / kSphereR;
    if (breakdown_rad > 0.0 && -d.dot(n) < std::cos(breakdown_rad)) continue;  // grazing: NaN
    r = static_cast<float>(t);
  }
  return img;
}

struct Outline {
  std::size_t targets = 0;
  std::size_t azimuth_bins_hit = 0;  // of 36 around the view axis
  double worst_limb_error_rad = 0.0;  // of P_b1's ray from the sphere's limb
  double worst_offset_error_m = 0.0;  // |P_t1 - P_b1| - offset_m
  double worst_off_ray_rad = 0.0;     // angle of P_t1 - P_b1 from P_b1's ray
  double worst_off_sphere_m = 0.0;    // of P_b1 from the sphere
};

Outline outline_of(const std::vector<Target>& targets, const Eigen::Vector3d& o, const TargetSettings& ts) {
  Outline out;
  const Eigen::Vector3d axis = (kSphereC - o).normalized();
  const Eigen::Vector3d e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
  const double limb = std::asin(kSphereR / (kSphereC - o).norm());
  std::vector<bool> bins(36, false);
  for (const Target& t : targets) {
    if (t.kind != TargetKind::kNearEdge) continue;
    ++out.targets;
    const Eigen::Vector3d ray = (t.surface_m - o).normalized();
    out.worst_limb_error_rad = std::max(out.worst_limb_error_rad, std::fabs(std::acos(std::clamp(ray.dot(axis), -1.0, 1.0)) - limb));
    out.worst_offset_error_m = std::max(out.worst_offset_error_m, std::fabs((t.position_m - t.surface_m).norm() - ts.offset_m));
    out.worst_off_ray_rad =
        std::max(out.worst_off_ray_rad, std::acos(std::clamp((t.position_m - t.surface_m).normalized().dot(ray), -1.0, 1.0)));
    out.worst_off_sphere_m = std::max(out.worst_off_sphere_m, std::fabs((t.surface_m - kSphereC).norm() - kSphereR));
    const double az = std::atan2(ray.dot(e2), ray.dot(e1));
    bins[static_cast<std::size_t>(std::clamp(static_cast<int>((az + std::numbers::pi) / (2 * std::numbers::pi) * 36), 0, 35))] = true;
  }
  out.azimuth_bins_hit = static_cast<std::size_t>(std::count(bins.begin(), bins.end(), true));
  return out;
}

TEST_F(Fixture, ASilhouetteAgainstEmptySpaceGivesTargetsAlongTheOutline) {
  const Eigen::Vector3d o(-0.55, 0.1, 0.3);
  const auto img = sphere_scan(o, rays, 0.0);
  const double pixel_rad = spec.fov_rad / spec.width;
  // the independent count: 4-neighbour pairs of a return and a no-return, both in the cone
  std::size_t pairs = 0;
  for (int v = 0; v < spec.height; ++v)
    for (int u = 0; u < spec.width; ++u) {
      const int i = v * spec.width + u;
      for (int j : {u + 1 < spec.width ? i + 1 : -1, v + 1 < spec.height ? i + spec.width : -1}) {
        if (j < 0 || !rays.in_cone(i) || !rays.in_cone(j)) continue;
        const float a = img.ranges_m[static_cast<std::size_t>(i)], b = img.ranges_m[static_cast<std::size_t>(j)];
        pairs += (std::isfinite(a) && std::isinf(b)) || (std::isinf(a) && std::isfinite(b));
      }
    }
  ASSERT_GT(pairs, 100U);
  TargetSettings ts;
  ts.silhouette_targets = true;
  ExtractionStats st;
  auto targets = extract_targets(img, rays, img.T_world_sensor, roi, ts, &st);
  ASSERT_TRUE(targets.has_value());
  EXPECT_EQ(st.discontinuities, 0U);  // a convex object alone: no jump between two returns
  EXPECT_EQ(st.silhouettes, pairs);
  EXPECT_EQ(st.outside_roi, 0U);
  ASSERT_EQ(targets->size(), pairs);
  const Outline line = outline_of(*targets, o, ts);
  EXPECT_EQ(line.targets, pairs);
  EXPECT_EQ(line.azimuth_bins_hit, 36U);  // all round the outline
  EXPECT_LT(line.worst_limb_error_rad, 1.5 * pixel_rad);  // P_b1 is the outline's last return
  EXPECT_LT(line.worst_off_sphere_m, 1e-5);
  EXPECT_LT(line.worst_offset_error_m, 1e-6);  // offset_m from it: the line to max range is long
  EXPECT_LT(line.worst_off_ray_rad, 1.5 * pixel_rad);  // behind it, along the ray
  for (const Target& t : *targets) {
    EXPECT_NEAR((t.other_end_m - o).norm(), spec.max_range_m, 1e-6);
    EXPECT_EQ(t.sensor_origin_m, o);
  }
  // the ROI bounds them as it bounds the jump's: a box holding only one side of the sphere
  const Eigen::AlignedBox3d front(Eigen::Vector3d(-0.3, -0.3, -0.05), Eigen::Vector3d(0.3, kSphereC.y(), 0.4));
  auto part = extract_targets(img, rays, img.T_world_sensor, front, ts, &st);
  ASSERT_TRUE(part.has_value());
  EXPECT_GT(part->size(), 0U);
  EXPECT_LT(part->size(), pairs);
  EXPECT_EQ(part->size() + st.outside_roi, pairs);
  for (const Target& t : *part) EXPECT_TRUE(front.contains(t.position_m));
  // the old rule alone finds nothing to scan here
  ts.silhouette_targets = false;
  targets = extract_targets(img, rays, img.T_world_sensor, roi, ts, &st);
  ASSERT_TRUE(targets.has_value());
  EXPECT_TRUE(targets->empty());
}

TEST_F(Fixture, AnOutlineSeenAtGrazingIncidenceIsBridged) {
  const Eigen::Vector3d o(-0.55, 0.1, 0.3);
  const auto img = sphere_scan(o, rays, 75.0 * std::numbers::pi / 180.0);
  const double pixel_rad = spec.fov_rad / spec.width;
  TargetSettings ts;
  ts.silhouette_targets = true;
  ts.silhouette_gap_px = 0;
  auto direct = extract_targets(img, rays, img.T_world_sensor, roi, ts);
  ts.silhouette_gap_px = TargetSettings{}.silhouette_gap_px;
  ASSERT_EQ(ts.silhouette_gap_px, 2);
  ExtractionStats st;
  auto bridged = extract_targets(img, rays, img.T_world_sensor, roi, ts, &st);
  ASSERT_TRUE(direct.has_value() && bridged.has_value());
  const Outline d = outline_of(*direct, o, ts), b = outline_of(*bridged, o, ts);
  // the grazing band (incidence over 75 degrees) is 1-2 pixels wide round the whole outline
  EXPECT_LT(d.targets * 4, b.targets);
  EXPECT_LT(d.azimuth_bins_hit, 30U);  // without the bridge most of the outline has none
  EXPECT_EQ(b.azimuth_bins_hit, 36U);
  EXPECT_EQ(st.silhouettes, b.targets);
  EXPECT_LT(b.worst_limb_error_rad, (ts.silhouette_gap_px + 1.5) * pixel_rad);
  EXPECT_LT(b.worst_off_sphere_m, 1e-5);
  EXPECT_LT(b.worst_offset_error_m, 1e-6);
}

TEST(TargetSettings, SilhouetteGapOutOfRangeIsRefused) {
  TargetSettings ts;
  ts.silhouette_gap_px = -1;
  EXPECT_FALSE(ts.validate().has_value());
  ts.silhouette_gap_px = 17;
  EXPECT_FALSE(ts.validate().has_value());
  ts.silhouette_gap_px = 16;
  EXPECT_TRUE(ts.validate().has_value());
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
