// Refusals: too little overlap and a degenerate (planar) scan are refused with a reason and never
// fused at the pose ICP produced; the failure policies; held-back scans retried; checkpoints.
#include <filesystem>
#include <numbers>

#include <gtest/gtest.h>

#include "bunny_fixture.hpp"
#include "vantage/scene/primitives.hpp"

namespace vantage::registration {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

testing::View exact(const geometry::Pose& T) { return {T, T}; }

TEST(Checks, LowOverlapIsRefusedHeldBackAndRetriedOnceTheModelGrows) {
  testing::BunnyWorld world;
  RegistrarSettings s;
  s.model.roi = world.roi();
  Registrar reg(s);
  const auto views = testing::ring_views(world.center(), 4, 0.45, 30 * kDeg, 0.0, 60 * kDeg);  // 0, 60, 120, 180
  ASSERT_EQ(reg.process(world.scan_input(exact(views[0]), 1)).scan.status, ScanStatus::kModelInitialised);
  // The far side first: nothing in the model overlaps it.
  const auto back = reg.process(world.scan_input(exact(views[3]), 2));
  EXPECT_EQ(back.scan.status, ScanStatus::kHeldBack);
  EXPECT_EQ(back.scan.reason, FailureReason::kLowOverlap) << back.scan.reason_text;
  EXPECT_LT(back.scan.overlap, s.min_overlap);
  EXPECT_NE(back.scan.reason_text.find("overlap"), std::string::npos);
  EXPECT_EQ(reg.model().version(), 1u);  // not fused
  EXPECT_EQ(reg.held_back(), 1u);
  // 60 and 120 degrees close the gap; after them the held-back scan registers.
  EXPECT_EQ(reg.process(world.scan_input(exact(views[1]), 3)).scan.status, ScanStatus::kRegistered);
  const auto third = reg.process(world.scan_input(exact(views[2]), 4));
  EXPECT_EQ(third.scan.status, ScanStatus::kRegistered);
  ASSERT_EQ(third.retried.size(), 1u);
  EXPECT_EQ(third.retried[0].sequence, 2u);
  EXPECT_EQ(third.retried[0].status, ScanStatus::kRegistered) << third.retried[0].reason_text;
  EXPECT_TRUE(third.retried[0].retried);
  EXPECT_LT(geometry::translation_distance(third.retried[0].T_world_sensor, views[3]), 0.003);
  EXPECT_EQ(third.updates.size(), 2u);  // the scan itself and the retried one
  EXPECT_EQ(reg.held_back(), 0u);
  EXPECT_EQ(reg.model().version(), 4u);
}

// The stall a figure-on-a-table run met: after the first scan every scan was refused for low
// overlap, held back and never fused, and the model stayed at a quarter of the object. Now a scan
// still refused after fuse_held_after_scans further scans is fused at its reported pose, and the
// scans held behind it register against what it added.
TEST(Checks, AScanHeldBackTooLongIsFusedAtItsReportedPoseAndTheOthersRegisterAgainstIt) {
  testing::BunnyWorld world;
  RegistrarSettings s;
  s.model.roi = world.roi();
  ASSERT_EQ(s.fuse_held_after_scans, 3u);
  Registrar reg(s);
  const auto views = testing::ring_views(world.center(), 2, 0.45, 30 * kDeg, 0.0, 180 * kDeg);
  ASSERT_EQ(reg.process(world.scan_input(exact(views[0]), 1)).scan.status, ScanStatus::kModelInitialised);
  // The far side, four times, reported 3 mm off: nothing in the model overlaps it.
  const geometry::Pose reported = views[1] * geometry::from_xyz_rpy({0.003, 0, 0}, {0, 0, 0});
  for (std::uint64_t seq = 2; seq <= 4; ++seq) {
    const auto out = reg.process(world.scan_input({views[1], reported}, seq));
    EXPECT_EQ(out.scan.status, ScanStatus::kHeldBack) << out.scan.reason_text;
    EXPECT_TRUE(out.retried.empty());
    EXPECT_EQ(reg.model().version(), 1u);
  }
  EXPECT_EQ(reg.held_back(), 3u);
  const auto out = reg.process(world.scan_input({views[1], reported}, 5));
  EXPECT_EQ(out.scan.status, ScanStatus::kHeldBack);  // refused itself, before the last resort
  ASSERT_EQ(out.retried.size(), 4u);
  // Scan 2 waited 3 scans: fused exactly where the arm said it was, and flagged.
  EXPECT_EQ(out.retried[0].sequence, 2u);
  EXPECT_EQ(out.retried[0].status, ScanStatus::kFusedAtReported);
  EXPECT_EQ(out.retried[0].reason, FailureReason::kLowOverlap);
  EXPECT_NE(out.retried[0].reason_text.find("fused at the reported pose"), std::string::npos) << out.retried[0].reason_text;
  EXPECT_TRUE(out.retried[0].T_world_sensor.isApprox(reported, 1e-12));
  // The same surface again: 3, 4 and 5 now register against it, next to the pose scan 2 was fused at.
  for (std::size_t i = 1; i < 4; ++i) {
    EXPECT_EQ(out.retried[i].status, ScanStatus::kRegistered) << out.retried[i].reason_text;
    EXPECT_LT(geometry::translation_distance(out.retried[i].T_world_sensor, reported), 0.0015);
  }
  EXPECT_EQ(reg.held_back(), 0u);
  EXPECT_EQ(reg.model().version(), 5u);  // every scan fused once
}

// The last resort is for low overlap only: a scan refused because the correction it needs is too
// large is evidence against its reported pose, and it never reaches the model however long it waits.
TEST(Checks, AScanRefusedForItsCorrectionIsNeverFusedByTheLastResort) {
  testing::BunnyWorld world;
  RegistrarSettings s;
  s.model.roi = world.roi();
  Registrar reg(s);
  const auto views = testing::ring_views(world.center(), 1, 0.45, 30 * kDeg, 0.0, 0.0);
  ASSERT_EQ(reg.process(world.scan_input(exact(views[0]), 1)).scan.status, ScanStatus::kModelInitialised);
  // The same view, reported turned 4 degrees about the viewing axis: ICP finds it, the check refuses it.
  const geometry::Pose reported = views[0] * geometry::from_xyz_rpy({0, 0, 0}, {0, 0, 4 * kDeg});
  const auto out = reg.process(world.scan_input({views[0], reported}, 2));
  ASSERT_EQ(out.scan.status, ScanStatus::kHeldBack);
  ASSERT_EQ(out.scan.reason, FailureReason::kCorrectionTooLarge) << out.scan.reason_text;
  for (std::uint64_t seq = 3; seq <= 7; ++seq) {  // scans with nothing in the ROI
    ScanInput empty;
    empty.sequence = seq;
    empty.T_world_sensor_reported = views[0];
    const auto o = reg.process(empty);
    EXPECT_EQ(o.scan.status, ScanStatus::kDiscarded);
    EXPECT_TRUE(o.retried.empty());
  }
  EXPECT_EQ(reg.held_back(), 1u);
  EXPECT_EQ(reg.model().version(), 1u);
}

// 0 turns the last resort off: the held-back scans wait (and are dropped beyond max_held_back).
TEST(Checks, WithoutTheLastResortHeldBackScansOnlyWait) {
  testing::BunnyWorld world;
  RegistrarSettings s;
  s.model.roi = world.roi();
  s.fuse_held_after_scans = 0;
  s.max_held_back = 2;
  Registrar reg(s);
  const auto views = testing::ring_views(world.center(), 2, 0.45, 30 * kDeg, 0.0, 180 * kDeg);
  reg.process(world.scan_input(exact(views[0]), 1));
  std::size_t discarded = 0;
  for (std::uint64_t seq = 2; seq <= 6; ++seq) {
    const auto out = reg.process(world.scan_input(exact(views[1]), seq));
    for (const auto& r : out.retried) discarded += r.status == ScanStatus::kDiscarded;
  }
  EXPECT_EQ(discarded, 3u);
  EXPECT_EQ(reg.held_back(), 2u);
  EXPECT_EQ(reg.model().version(), 1u);
}

TEST(Checks, LowOverlapWithFuseAtReportedFusesAtTheReportedPoseAndFlags) {
  testing::BunnyWorld world;
  RegistrarSettings s;
  s.model.roi = world.roi();
  s.on_failure = FailurePolicy::kFuseAtReported;
  Registrar reg(s);
  const auto views = testing::ring_views(world.center(), 2, 0.45, 30 * kDeg, 0.0, 180 * kDeg);
  reg.process(world.scan_input(exact(views[0]), 1));
  const geometry::Pose reported = views[1] * geometry::from_xyz_rpy({0.004, 0, 0}, {0, 0.3 * kDeg, 0});
  const auto out = reg.process(world.scan_input({views[1], reported}, 2));
  EXPECT_EQ(out.scan.status, ScanStatus::kFusedAtReported);
  EXPECT_EQ(out.scan.reason, FailureReason::kLowOverlap);
  EXPECT_TRUE(out.scan.T_world_sensor.isApprox(reported, 1e-12));  // exactly the reported pose
  EXPECT_EQ(reg.model().version(), 2u);
  EXPECT_GT(out.scan.points_fused, 1000u);
}

class PlaneWorld {
 public:
  PlaneWorld() : scanner_(sensor_model::SensorSpec{}, sensor_sim::NoiseSettings{}) {
    geometry::Pose T = geometry::Pose::Identity();
    T.translation() = Eigen::Vector3d(0.4, 0.0, 0.2);
    EXPECT_TRUE(scanner_.caster().add_static(scene::make_grid(1.0, 4).transformed(T)).has_value());
    roi_.min_m = {0.25, -0.15, 0.19};
    roi_.max_m = {0.55, 0.15, 0.35};
  }
  ScanInput scan(const geometry::Pose& T_true, const geometry::Pose& T_reported, std::uint64_t seq) {
    sensor_sim::ReportedState rep;
    rep.sequence = seq;
    rep.T_world_sensor = T_reported;
    auto image = scanner_.scan(T_true, rep, {});
    EXPECT_TRUE(image.has_value());
    return scan_from_image(*image, scanner_.rays());
  }
  Aabb roi() const { return roi_; }
  // Two overlapping views of the plane from 0.4 m above it.
  static geometry::Pose view_a() { return look_at_plane({0.4, -0.1, 0.6}); }
  static geometry::Pose view_b() { return look_at_plane({0.45, 0.05, 0.6}); }
  // The first scan (view a, reported exactly) starts the model; the outcome of the second (view b,
  // reported off by `offset_m` in the world frame).
  ProcessOutcome two_scans(Registrar& reg, const Eigen::Vector3d& offset_m) {
    EXPECT_EQ(reg.process(scan(view_a(), view_a(), 1)).scan.status, ScanStatus::kModelInitialised);
    return reg.process(scan(view_b(), geometry::Pose(Eigen::Translation3d(offset_m)) * view_b(), 2));
  }

 private:
  static geometry::Pose look_at_plane(const Eigen::Vector3d& from) {
    return geometry::look_along(from, Eigen::Vector3d(0.4, 0.0, 0.2) - from);
  }
  sensor_sim::Scanner scanner_;
  Aabb roi_;
};

TEST(Checks, APlaneIsDegenerateAndRefused) {
  for (const FailurePolicy policy : {FailurePolicy::kHoldBack, FailurePolicy::kFuseAtReported, FailurePolicy::kDiscard}) {
    PlaneWorld world;
    RegistrarSettings s;
    s.model.roi = world.roi();
    s.on_failure = policy;
    s.hold_degenerate_directions = false;
    Registrar reg(s);
    // Reported 5 mm off along the plane: ICP cannot see that, and must not pretend it did.
    const auto out = world.two_scans(reg, {0.005, 0.0, 0.0});
    const geometry::Pose reported = geometry::Pose(Eigen::Translation3d(0.005, 0.0, 0.0)) * world.view_b();
    EXPECT_EQ(out.scan.reason, FailureReason::kDegenerate) << out.scan.reason_text;
    EXPECT_NE(out.scan.reason_text.find("degenerate"), std::string::npos);
    EXPECT_LT(out.scan.degeneracy_ratio, s.min_degeneracy_ratio);
    EXPECT_GT(out.scan.overlap, 0.5);  // plenty of overlap: the refusal is for degeneracy alone
    EXPECT_TRUE(out.scan.T_world_sensor.isApprox(reported, 1e-12));
    switch (policy) {
      case FailurePolicy::kHoldBack:
        EXPECT_EQ(out.scan.status, ScanStatus::kHeldBack);
        EXPECT_EQ(reg.model().version(), 1u);
        break;
      case FailurePolicy::kFuseAtReported:
        EXPECT_EQ(out.scan.status, ScanStatus::kFusedAtReported);
        EXPECT_EQ(reg.model().version(), 2u);
        break;
      case FailurePolicy::kDiscard:
        EXPECT_EQ(out.scan.status, ScanStatus::kDiscarded);
        EXPECT_EQ(reg.model().version(), 1u);
        break;
    }
  }
}

// The default: a plane constrains three directions (along its normal, the two tilts) and leaves
// three (sliding in it, turning about its normal). The scan registers in the first three and keeps
// the reported pose in the others: the 3 mm error off the plane is corrected, the 5 mm along it is
// kept (no scan of a plane can see it), and nothing slides on noise.
TEST(Checks, APlaneRegistersInTheDirectionsItConstrains) {
  PlaneWorld world;
  RegistrarSettings s;
  s.model.roi = world.roi();
  Registrar reg(s);
  const geometry::Pose b = world.view_b();
  const auto out = world.two_scans(reg, {0.005, 0.0, 0.003});
  ASSERT_EQ(out.scan.status, ScanStatus::kRegistered) << out.scan.reason_text;
  EXPECT_EQ(out.scan.held_directions, 3);
  EXPECT_NE(out.scan.reason_text.find("3 weak directions kept at the reported pose"), std::string::npos)
      << out.scan.reason_text;
  const Eigen::Vector3d err = out.scan.T_world_sensor.translation() - b.translation();
  EXPECT_NEAR(err.z(), 0.0, 0.0005);   // off the plane: corrected
  EXPECT_NEAR(err.x(), 0.005, 0.0005);  // along it: kept as reported
  EXPECT_NEAR(err.y(), 0.0, 0.0005);
  EXPECT_LT(Eigen::AngleAxisd(out.scan.T_world_sensor.rotation().transpose() * b.rotation()).angle(), 0.002);
  EXPECT_EQ(reg.model().version(), 2u);
}

// Returns of the robot's own links are dropped before registration: exactly the points inside a
// sphere at the reported pose (world frame), whatever the sensor's pose.
TEST(Checks, ReturnsInsideTheRobotsSpheresAreDropped) {
  ScanInput scan;
  scan.T_world_sensor_reported = Eigen::Isometry3d::Identity();
  scan.T_world_sensor_reported.translation() = Eigen::Vector3d(0.1, -0.2, 0.5);
  scan.T_world_sensor_reported.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()).toRotationMatrix();
  // A line of points along the sensor's z axis, 1 cm apart, from 0.10 to 0.59 m.
  for (int i = 0; i < 50; ++i) scan.points_sensor.emplace_back(0.0f, 0.0f, 0.10f + 0.01f * static_cast<float>(i));
  // A sphere of 0.045 m around the point at 0.30 m holds 9 of them (0.26 .. 0.34).
  const Eigen::Vector3d c = scan.T_world_sensor_reported * Eigen::Vector3d(0.0, 0.0, 0.30);
  const std::vector<kinematics::Sphere> robot{{c, 0.045}, {Eigen::Vector3d(5, 5, 5), 1.0}};
  EXPECT_EQ(drop_robot_points(scan, robot), 9u);
  EXPECT_EQ(scan.points_sensor.size(), 41u);
  for (const auto& p : scan.points_sensor) EXPECT_GT(std::abs(p.z() - 0.30f), 0.045f);
  EXPECT_EQ(drop_robot_points(scan, {}), 0u);
}

TEST(Checks, InvalidPoseAndEmptyScanAreRefused) {
  testing::BunnyWorld world;
  RegistrarSettings s;
  s.model.roi = world.roi();
  Registrar reg(s);
  ScanInput bad;
  bad.sequence = 1;
  bad.T_world_sensor_reported.matrix()(0, 3) = std::numeric_limits<double>::quiet_NaN();
  bad.points_sensor.assign(500, Eigen::Vector3f(0, 0, 0.5));
  EXPECT_EQ(reg.process(bad).scan.reason, FailureReason::kInvalidInput);
  ScanInput empty;
  empty.sequence = 2;
  const auto out = reg.process(empty);
  EXPECT_EQ(out.scan.status, ScanStatus::kDiscarded);
  EXPECT_EQ(out.scan.reason, FailureReason::kTooFewPoints);
  EXPECT_EQ(reg.model().version(), 0u);
  EXPECT_TRUE(reg.model().empty());
}

TEST(Checks, SettingsAreValidated) {
  RegistrarSettings s;
  s.model.roi.min_m = {0.0, 0.0, 0.0};
  s.model.roi.max_m = {0.3, 0.3, 0.3};
  EXPECT_TRUE(s.validate().has_value());
  s.min_overlap = 1.5;
  EXPECT_FALSE(s.validate().has_value());
  EXPECT_THROW(Registrar{s}, ConfigError);
  s.min_overlap = 0.3;
  s.model.voxel_m = 0.0;
  EXPECT_FALSE(s.validate().has_value());
}

TEST(Model, CheckpointRoundTripAndVersionedUpdates) {
  testing::BunnyWorld world;
  RegistrarSettings s;
  s.model.roi = world.roi();
  Registrar reg(s);
  const auto views = testing::ring_views(world.center(), 2, 0.45, 30 * kDeg, 0.0, 40 * kDeg);
  const auto first = reg.process(world.scan_input(exact(views[0]), 1));
  ASSERT_EQ(first.updates.size(), 1u);
  EXPECT_EQ(first.updates[0].base_version, 0u);
  EXPECT_EQ(first.updates[0].new_version, 1u);
  EXPECT_EQ(first.updates[0].created, reg.model().size());
  EXPECT_EQ(first.updates[0].changed.size(), reg.model().size());
  const std::size_t size1 = reg.model().size();
  const auto second = reg.process(world.scan_input(exact(views[1]), 2));
  ASSERT_EQ(second.updates.size(), 1u);
  const ModelUpdate& u = second.updates[0];
  EXPECT_EQ(u.base_version, 1u);
  EXPECT_EQ(u.new_version, 2u);
  EXPECT_EQ(u.created, reg.model().size() - size1);
  EXPECT_LT(u.changed.size(), reg.model().size());  // only what changed
  for (std::size_t i = 1; i < u.changed.size(); ++i) ASSERT_LT(u.changed[i - 1].id, u.changed[i].id);
  for (const auto& p : u.changed) {
    ASSERT_LT(p.id, reg.model().size());
    EXPECT_EQ(p.position_m, reg.model().points()[p.id].position_m);
  }

  const auto file = std::filesystem::temp_directory_path() / "vantage_registration_model_test.bin";
  ASSERT_TRUE(reg.model().save(file).has_value());
  auto loaded = ObjectModel::load(file, s.model);
  ASSERT_TRUE(loaded.has_value()) << loaded.error().describe();
  EXPECT_EQ(loaded->version(), reg.model().version());
  ASSERT_EQ(loaded->size(), reg.model().size());
  for (std::size_t i = 0; i < loaded->size(); ++i) {
    const auto& a = loaded->points()[i];
    const auto& b = reg.model().points()[i];
    ASSERT_EQ(a.observations, b.observations);
    ASSERT_LT((a.position_m - b.position_m).norm(), 1e-5f);
    ASSERT_LT((a.normal - b.normal).norm(), 1e-3f);
  }
  ModelSettings other = s.model;
  other.voxel_m = 0.004;
  EXPECT_FALSE(ObjectModel::load(file, other).has_value());
  std::filesystem::resize_file(file, 100);
  EXPECT_FALSE(ObjectModel::load(file, s.model).has_value());
  std::filesystem::remove(file);
  EXPECT_EQ(ObjectModel::load(file, s.model).error().code, ErrorCode::kNotFound);
}

}  // namespace
}  // namespace vantage::registration
