// Conversions and validation of the shared message types, without any participant: round trips
// bit for bit, and every kind of malformed field rejected with a reason naming it.

#include <bit>
#include <cmath>
#include <limits>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "support/test_images.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/validate.hpp"

namespace vantage::dds {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

template <typename T>
std::string reason(const Expected<T>& result) {
  return result ? std::string("(accepted)") : result.error().message;
}

TEST(Pose, RoundTripOverManyRandomPoses) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int i = 0; i < 500; ++i) {
    const geometry::Pose pose = geometry::from_xyz_rpy({u(rng), u(rng), u(rng)}, {u(rng), u(rng), u(rng)});
    auto back = to_pose(to_msg(pose));
    ASSERT_TRUE(back) << reason(back);
    EXPECT_LT((back->matrix() - pose.matrix()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_TRUE(geometry::is_rigid(*back, 1e-12));
  }
}

TEST(Pose, RejectsNonFiniteAndNonUnit) {
  msg::Pose p = to_msg(geometry::Pose::Identity());
  EXPECT_TRUE(to_pose(p));
  auto bad = p;
  bad.position().y(kNaN);
  EXPECT_NE(reason(to_pose(bad)).find("position = (0, nan, 0) is not finite"), std::string::npos) << reason(to_pose(bad));
  bad = p;
  bad.position().z(kInf);
  EXPECT_FALSE(to_pose(bad));
  bad = p;
  bad.orientation().x(kNaN);
  EXPECT_NE(reason(to_pose(bad)).find("orientation"), std::string::npos);
  bad = p;
  bad.orientation().w(0.999);
  EXPECT_NE(reason(to_pose(bad)).find("not a unit quaternion"), std::string::npos);
  bad = p;
  bad.orientation().w(1.0 + 0.5e-6);  // within tolerance: accepted and renormalised
  auto ok = to_pose(bad);
  ASSERT_TRUE(ok);
  EXPECT_TRUE(geometry::is_rigid(*ok, 1e-12));
  bad.orientation().w(0.0);  // all-zero quaternion
  EXPECT_FALSE(to_pose(bad));
}

TEST(Header, MakeAndReadBack) {
  const auto h = make_header("run-7", 42, "world", 123456789);
  auto data = from_msg(h);
  ASSERT_TRUE(data);
  EXPECT_EQ(data->run_id, "run-7");
  EXPECT_EQ(data->scan_sequence, 42u);
  EXPECT_EQ(data->stamp_ns, 123456789u);
  EXPECT_EQ(data->frame_id, "world");
  EXPECT_THROW(make_header(std::string(65, 'x'), 1, "world"), std::length_error);
  EXPECT_NO_THROW(make_header(std::string(64, 'x'), 1, "world"));
  auto control = h;
  control.frame_id("wor\nld");
  EXPECT_NE(reason(from_msg(control)).find("header.frame_id contains a control character"), std::string::npos);
}

TEST(JointState, RoundTripAndNonFinite) {
  Joints q;
  q << 0.1, -0.2, 0.3, -0.4, 0.5, -0.6;
  const Joints v = Joints::Constant(0.01);
  const auto m = to_msg(make_header("r", 1, "base"), q, v);
  auto back = from_msg(m);
  ASSERT_TRUE(back) << reason(back);
  EXPECT_EQ(back->positions_rad, q);
  EXPECT_EQ(back->velocities_rad_s, v);
  auto bad = m;
  bad.positions_rad()[4] = kNaN;
  EXPECT_NE(reason(from_msg(bad)).find("positions_rad[4] = nan is not finite"), std::string::npos) << reason(from_msg(bad));
  bad = m;
  bad.velocities_rad_s()[0] = -kInf;
  EXPECT_FALSE(from_msg(bad));
}

TEST(RangeImage, MessageToSensorModelAndBackIsBitExact) {
  const auto m = testing::pattern_image(5, 17);
  auto image = to_range_image(m);
  ASSERT_TRUE(image) << reason(image);
  EXPECT_EQ(image->sequence, 17u);
  EXPECT_EQ(image->spec.width, 256);
  EXPECT_EQ(image->spec.height, 256);
  EXPECT_EQ(image->spec.fov_rad, m.fov_rad());
  EXPECT_EQ(image->spec.min_range_m, 0.06);
  EXPECT_EQ(image->spec.max_range_m, 3.0);
  EXPECT_EQ(testing::first_bit_difference(image->ranges_m, m.ranges_m()), -1);
  EXPECT_EQ(to_array(image->joints_rad), m.joints_rad());
  auto back = to_msg(*image, "test-run", "sensor", m.request_id());
  ASSERT_TRUE(back) << reason(back);
  EXPECT_EQ(testing::first_bit_difference(back->ranges_m(), m.ranges_m()), -1);
  EXPECT_EQ(back->header().scan_sequence(), 17u);
  EXPECT_EQ(back->request_id(), m.request_id());
  // Stamps go through double seconds: exact to well below a microsecond.
  EXPECT_NEAR(static_cast<double>(back->header().stamp_ns()), static_cast<double>(m.header().stamp_ns()), 1000.0);
  auto pose = to_pose(back->T_world_sensor());
  ASSERT_TRUE(pose);
  EXPECT_LT((pose->matrix() - to_pose(m.T_world_sensor())->matrix()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(RangeImage, RejectsEveryMalformedField) {
  const auto good = testing::pattern_image(9, 1);
  ASSERT_TRUE(validate(good));
  struct Case {
    const char* what;
    std::function<void(msg::RangeImage&)> spoil;
    const char* reason;
  };
  const std::vector<Case> cases = {
      {"short", [](auto& m) { m.ranges_m().pop_back(); }, "ranges_m has 65535 values, expected width x height = 256x256 = 65536"},
      {"long", [](auto& m) { m.ranges_m().push_back(1.0f); }, "ranges_m has 65537 values"},
      {"width 0", [](auto& m) { m.width(0); }, "image size 0x256 is empty"},
      {"too big", [](auto& m) { m.width(1024); m.height(1024); }, "exceeds 131072 pixels"},
      {"enum", [](auto& m) { m.angular_model(static_cast<msg::AngularModel>(3)); }, "angular_model = 3 is not a known value"},
      {"fov", [](auto& m) { m.fov_rad(4.0); }, "fov_rad = 4 outside (0, pi)"},
      {"fov nan", [](auto& m) { m.fov_rad(kNaN); }, "fov_rad = nan"},
      {"ranges", [](auto& m) { m.min_range_m(3.0); m.max_range_m(1.0); }, "need 0 <= min < max < inf"},
      {"max inf", [](auto& m) { m.max_range_m(kInf); }, "need 0 <= min < max < inf"},
      {"pose nan", [](auto& m) { m.T_world_sensor().position().x(kNaN); }, "T_world_sensor: position = (nan"},
      {"quat", [](auto& m) { m.T_world_sensor().orientation().x(m.T_world_sensor().orientation().x() + 0.1); }, "not a unit quaternion"},
      {"joint", [](auto& m) { m.joints_rad()[2] = kInf; }, "joints_rad[2] = inf is not finite"},
      {"negative", [](auto& m) { m.ranges_m()[1000] = -1.0f; }, "ranges_m[1000] = -1 is negative"},
      {"run id", [](auto& m) { m.header().run_id("a\tb"); }, "header.run_id contains a control character"},
  };
  for (const auto& c : cases) {
    auto m = good;
    c.spoil(m);
    const auto result = validate(m);
    ASSERT_FALSE(result) << c.what;
    EXPECT_NE(result.error().message.find(c.reason), std::string::npos) << c.what << ": " << result.error().message;
    EXPECT_EQ(result.error().code, ErrorCode::kInvalidArgument);
    EXPECT_FALSE(to_range_image(m)) << c.what;
  }
}

TEST(RangeImage, SensorModelImageTooLargeForTheIdlIsRefused) {
  sensor_model::RangeImage image;
  image.spec.width = 512;
  image.spec.height = 512;
  image.ranges_m.assign(512 * 512, 1.0f);
  auto m = to_msg(image, "run");
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find("exceeds the IDL bound"), std::string::npos);
}

TEST(Enums, KnownValuesOnly) {
  EXPECT_TRUE(is_known(msg::kPlanOk));
  EXPECT_TRUE(is_known(msg::kPlanFailed));
  EXPECT_TRUE(is_known(msg::kPlanNothingToExplore));
  EXPECT_TRUE(is_known(msg::kPlanGoalsUnknown));
  EXPECT_FALSE(is_known(static_cast<msg::PlanStatus>(msg::kPlanGoalsUnknown + 1)));
  EXPECT_TRUE(is_known(msg::kViewPlanFailed));
  EXPECT_FALSE(is_known(static_cast<msg::ViewPlanStatus>(99)));
  EXPECT_FALSE(is_known(static_cast<msg::MotionOutcome>(3)));
  EXPECT_FALSE(is_known(static_cast<msg::ServiceState>(6)));
  EXPECT_FALSE(is_known(static_cast<msg::GoalFailure>(6)));
  EXPECT_FALSE(is_known(static_cast<msg::RegistrationStatus>(6)));
  EXPECT_FALSE(is_known(static_cast<msg::MapEncoding>(1)));
  EXPECT_TRUE(is_known(msg::kPlanExploreForViews));
  EXPECT_TRUE(is_known(msg::kPlanSweep));
  EXPECT_FALSE(is_known(static_cast<msg::PlanMode>(4)));
  EXPECT_FALSE(is_known(static_cast<msg::ViewPlanMethod>(4)));
  EXPECT_EQ(to_string(msg::kPlanAllGoalsInCollision), "all_goals_in_collision");
}

// A plan's outcome crosses the PlanResult message one value for one value: goals in unknown space
// stay that, not "in collision" (the two were one message value), and every message value comes
// back as a distinct core value.
TEST(Enums, EveryPlanStatusCrossesTheMessageAsItself) {
  std::set<int> messages;
  for (int v = 0; v <= static_cast<int>(PlanStatus::kFailed); ++v) {
    const auto status = static_cast<PlanStatus>(v);
    const msg::PlanStatus m = to_msg(status);
    EXPECT_TRUE(is_known(m)) << to_string(status);
    EXPECT_EQ(from_msg(m), status) << to_string(status);
    messages.insert(static_cast<int>(m));
  }
  EXPECT_EQ(messages.size(), static_cast<std::size_t>(PlanStatus::kFailed) + 1);
  EXPECT_EQ(to_msg(PlanStatus::kGoalsUnknown), msg::kPlanGoalsUnknown);
  EXPECT_EQ(from_msg(static_cast<msg::PlanStatus>(99)), PlanStatus::kFailed);
}

// What an exploration should resolve crosses the PlanRequest's mode as itself, each value its own
// mode; the modes that are no exploration carry no weights.
TEST(Enums, EveryExploreWeightsCrossesTheMessageAsItself) {
  std::set<int> modes;
  for (const ExploreWeights w : {ExploreWeights::kViewsAndRoadmap, ExploreWeights::kViewsOnly}) {
    const msg::PlanMode m = to_msg(w);
    EXPECT_TRUE(is_known(m));
    EXPECT_EQ(explore_weights_of(m), w);
    modes.insert(static_cast<int>(m));
  }
  EXPECT_EQ(modes.size(), 2U);
  EXPECT_EQ(to_msg(ExploreWeights::kViewsOnly), msg::kPlanExploreForViews);
  EXPECT_EQ(explore_weights_of(msg::kPlanToViews), std::nullopt);
  EXPECT_EQ(explore_weights_of(msg::kPlanSweep), std::nullopt);
}

// The view planner crosses the ViewPlanRequest's method as itself, each its own message value;
// brute force (a benchmark reference) and unknown values are refused by name.
TEST(Enums, EveryViewMethodCrossesTheMessageAsItself) {
  std::set<int> messages;
  for (const auto& [method, name] : kViewMethodNames) {
    const msg::ViewPlanMethod m = to_msg(method);
    EXPECT_TRUE(is_known(m)) << name;
    EXPECT_EQ(from_msg(m), method) << name;
    messages.insert(static_cast<int>(m));
  }
  EXPECT_EQ(messages.size(), kViewMethodNames.size());
  EXPECT_EQ(to_msg(ViewMethod::kVolumetric), msg::kMethodUnknownVolume);
  EXPECT_NE(reason(from_msg(msg::kMethodBruteForce)).find("brute force"), std::string::npos);
  EXPECT_EQ(reason(from_msg(static_cast<msg::ViewPlanMethod>(9))), "unknown view plan method 9");
}

msg::TrajectoryPoint point(double t) {
  msg::TrajectoryPoint p;
  p.time_from_start_s(t);
  return p;
}

TEST(Trajectory, TimesMustIncrease) {
  msg::JointTrajectory t;
  t.header(make_header("r", 1, "base"));
  EXPECT_NE(reason(Expected<void>(validate(t))).find("points is empty"), std::string::npos);
  t.points({point(0.0), point(0.5), point(1.0)});
  EXPECT_TRUE(validate(t));
  t.points({point(0.0), point(0.5), point(0.5)});
  EXPECT_NE(validate(t).error().message.find("points[2].time_from_start_s = 0.5 does not increase"), std::string::npos);
  t.points({point(0.0), point(0.5)});
  t.points()[1].positions_rad()[3] = kNaN;
  EXPECT_NE(validate(t).error().message.find("points[1]: positions_rad[3] = nan"), std::string::npos);
}

TEST(PlanMessages, RequestAndResultChecks) {
  msg::PlanRequest r;
  r.header(make_header("r", 1, "world"));
  r.mode(msg::kPlanToViews);
  r.time_budget_s(5.0);
  EXPECT_NE(validate(r).error().message.find("mode to_views with no goals"), std::string::npos);
  msg::PlanGoal g;
  g.T_world_sensor(to_msg(geometry::Pose::Identity()));
  r.goals({g, g});
  EXPECT_TRUE(validate(r));
  r.goals()[1].T_world_sensor().orientation().w(2.0);
  EXPECT_NE(validate(r).error().message.find("goals[1].T_world_sensor: orientation has norm 2"), std::string::npos);
  r.goals()[1] = g;
  r.mode(static_cast<msg::PlanMode>(9));
  EXPECT_NE(validate(r).error().message.find("mode = 9"), std::string::npos);
  r.mode(msg::kPlanExploreForViews);
  EXPECT_TRUE(validate(r));
  const auto goals = r.goals();
  r.goals().clear();
  EXPECT_NE(validate(r).error().message.find("mode explore_for_views with no goals"), std::string::npos);
  r.goals(goals);
  r.mode(msg::kPlanExplore);
  r.time_budget_s(0.0);
  EXPECT_NE(validate(r).error().message.find("time_budget_s = 0 must be > 0"), std::string::npos);

  msg::PlanResult p;
  p.header(make_header("r", 1, "world"));
  p.status(msg::kPlanNoIk);
  p.chosen_goal_index(-1);
  p.goal_results().resize(2);
  p.goal_results()[0].failure(msg::kGoalNoIk);
  p.goal_results()[1].failure(msg::kGoalNoIk);
  EXPECT_TRUE(validate(p));
  p.status(msg::kPlanOk);
  EXPECT_NE(validate(p).error().message.find("status ok with an empty trajectory"), std::string::npos);
  p.trajectory({point(0.0), point(1.0)});
  p.goal_T_world_sensor(to_msg(geometry::Pose::Identity()));
  p.chosen_goal_index(1);
  EXPECT_TRUE(validate(p));
  p.chosen_goal_index(2);
  EXPECT_NE(validate(p).error().message.find("chosen_goal_index = 2 but only 2 goal results"), std::string::npos);
  p.chosen_goal_index(0);
  p.goal_results()[1].failure(static_cast<msg::GoalFailure>(40));
  EXPECT_NE(validate(p).error().message.find("goal_results[1].failure = 40"), std::string::npos);
}

TEST(ViewMessages, RequestAndCandidateChecks) {
  msg::ViewPlanRequest r;
  r.header(make_header("r", 1, "world"));
  r.method(msg::kMethodPaper);
  r.top_k(10);
  r.time_budget_s(2.0);
  EXPECT_TRUE(validate(r));
  r.top_k(0);
  EXPECT_NE(validate(r).error().message.find("top_k = 0 outside 1..256"), std::string::npos);
  r.top_k(10);
  msg::ViewTarget t;
  t.normal().z(0.5);
  r.targets({t});
  EXPECT_TRUE(validate(r));  // passed on: the nbv node answers a bad target with a status and reason
  r.targets(std::vector<msg::ViewTarget>(msg::kMaxViewTargets + 1));
  EXPECT_NE(validate(r).error().message.find("targets"), std::string::npos);
  r.targets({});

  msg::ViewCandidates c;
  c.header(make_header("r", 1, "world"));
  c.status(msg::kViewPlanOk);
  EXPECT_NE(validate(c).error().message.find("status ok with no candidates"), std::string::npos);
  msg::ViewCandidate v;
  v.T_world_sensor(to_msg(geometry::Pose::Identity()));
  v.viewing_axis().z(1.0);
  v.overlap_fraction(0.3);
  c.candidates({v});
  EXPECT_TRUE(validate(c));
  c.candidates()[0].overlap_fraction(1.5);
  EXPECT_NE(validate(c).error().message.find("candidates[0].overlap_fraction = 1.5 outside [0, 1]"), std::string::npos);
  c.candidates()[0].overlap_fraction(0.3);
  c.candidates()[0].score(kNaN);
  EXPECT_NE(validate(c).error().message.find("candidates[0].score = nan"), std::string::npos);
}

TEST(MapMessages, DeltaAndSnapshotChecks) {
  msg::MapDelta d;
  d.header(make_header("r", 1, "world"));
  d.base_version(3);
  d.new_version(4);
  d.grid().voxel_m(0.01);
  d.grid().dims({256, 256, 256});
  d.payload({1, 2, 3});
  EXPECT_TRUE(validate(d));
  d.new_version(3);
  EXPECT_NE(validate(d).error().message.find("new_version 3 is not after base_version 3"), std::string::npos);
  d.new_version(4);
  d.grid().dims({0, 256, 256});
  EXPECT_NE(validate(d).error().message.find("grid: dims[0] = 0 outside 1..65536"), std::string::npos);
  d.grid().dims({4096, 4096, 4096});
  EXPECT_NE(validate(d).error().message.find("too many for 32-bit indices"), std::string::npos);
  d.grid().dims({256, 256, 256});
  d.grid().voxel_m(-0.01);
  EXPECT_NE(validate(d).error().message.find("voxel_m = -0.01 must be > 0"), std::string::npos);
  d.grid().voxel_m(0.01);
  d.encoding(static_cast<msg::MapEncoding>(5));
  EXPECT_NE(validate(d).error().message.find("encoding = 5"), std::string::npos);
  d.encoding(msg::kMapEncodingVmd1);
  d.payload().clear();
  EXPECT_NE(validate(d).error().message.find("payload is empty"), std::string::npos);

  msg::MapSnapshot s;
  s.header(make_header("r", 1, "world"));
  s.grid().voxel_m(0.01);
  s.grid().dims({8, 8, 8});
  s.payload({1});
  EXPECT_TRUE(validate(s));
}

TEST(ModelMessages, RegisteredScanAndUpdateChecks) {
  msg::RegisteredScan r;
  r.header(make_header("r", 1, "world"));
  r.T_world_sensor(to_msg(geometry::Pose::Identity()));
  r.inlier_fraction(0.9);
  EXPECT_TRUE(validate(r));
  r.fitness_rmse_m(-1.0);
  EXPECT_NE(validate(r).error().message.find("fitness_rmse_m = -1"), std::string::npos);
  r.fitness_rmse_m(0.002);
  r.status(static_cast<msg::RegistrationStatus>(17));
  EXPECT_NE(validate(r).error().message.find("status = 17"), std::string::npos);

  msg::ModelUpdate u;
  u.header(make_header("r", 1, "world"));
  u.base_model_version(1);
  u.model_version(2);
  msg::ModelPoint p;
  p.normal({0.0f, 1.0f, 0.0f});
  u.points({p});
  EXPECT_TRUE(validate(u));
  u.points()[0].normal({0.0f, 0.0f, 0.0f});  // "not estimated"
  EXPECT_TRUE(validate(u));
  u.points()[0].normal({0.0f, 2.0f, 0.0f});
  EXPECT_NE(validate(u).error().message.find("points[0].normal has norm 2"), std::string::npos);
  u.points()[0].normal({0.0f, 1.0f, 0.0f});
  u.points()[0].position_m({0.0f, std::numeric_limits<float>::quiet_NaN(), 0.0f});
  EXPECT_NE(validate(u).error().message.find("points[0].position_m[1] = nan"), std::string::npos);
}

TEST(StatusMessages, ServiceStatusChecks) {
  msg::ServiceStatus s;
  s.header(make_header("r", 0, ""));
  EXPECT_NE(validate(s).error().message.find("service is empty"), std::string::npos);
  s.service("mapping");
  EXPECT_TRUE(validate(s));
  s.state(static_cast<msg::ServiceState>(12));
  EXPECT_NE(validate(s).error().message.find("state = 12"), std::string::npos);
  s.state(msg::kStateReady);
  msg::StageTiming t;
  t.stage("integrate");
  t.mean_s(kNaN);
  s.stages({t});
  EXPECT_NE(validate(s).error().message.find("stages[0].mean_s = nan"), std::string::npos);
  s.stages({});
  msg::OutputMatch o;
  o.topic("vantage/map/delta");
  o.matched_readers(3);
  s.outputs({o});
  EXPECT_TRUE(validate(s));
  s.outputs()[0].topic("");
  EXPECT_NE(validate(s).error().message.find("outputs[0].topic is empty"), std::string::npos);
  s.outputs()[0].topic("vantage/\x01");
  EXPECT_NE(validate(s).error().message.find("outputs[0].topic contains a control character (0x01)"), std::string::npos);
  s.outputs(std::vector<msg::OutputMatch>(msg::kMaxOutputs + 1, o));  // the generated type does not enforce the bound
  EXPECT_NE(validate(s).error().message.find("outputs has 17 elements, more than the bound 16"), std::string::npos);
}

TEST(MotionResultMessages, OutcomeChecks) {
  msg::MotionResult m;
  m.header(make_header("r", 1, "base"));
  m.outcome(msg::kMotionCollision);
  m.reason("link 3 touched the table");
  EXPECT_TRUE(validate(m));
  m.outcome(static_cast<msg::MotionOutcome>(5));
  EXPECT_NE(validate(m).error().message.find("outcome = 5"), std::string::npos);
  m.outcome(msg::kMotionReached);
  m.duration_s(-2.0);
  EXPECT_FALSE(validate(m));
}

}  // namespace
}  // namespace vantage::dds
