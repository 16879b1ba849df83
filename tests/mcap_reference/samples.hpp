#pragma once
// Test messages for the recording tests: one of every top-level Vantage type, serialised with the
// generated PubSubTypes, with the values a decoder can get wrong.

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "vantage/dds/topics.hpp"
#include "vantage/map/map_delta.hpp"
#include "vantage/tools/cdr.hpp"

namespace vantage::test {

using json = nlohmann::ordered_json;
namespace topics = dds::topics;

struct Sample {
  std::string topic;
  std::string schema;
  std::vector<std::byte> cdr;
  json exact;  // the fields as Foxglove's reader must decode them
};

template <typename T>
inline void add(std::vector<Sample>& out, const dds::Topic<T>& topic, const T& message) {
  tools::JsonOptions exact;
  exact.style = tools::JsonStyle::kExact;
  out.push_back({std::string(topic.name), std::string("vantage::msg::") + dds::TypeSupportOf<T>::kName,
                 tools::to_cdr(message), tools::to_json(message, exact)});
}

inline void set_header(msg::Header& h, std::uint64_t seq) {
  h.run_id("bunny-20251224-101500");
  h.scan_sequence(seq);
  h.stamp_ns(1'766'571'300'123'456'789ULL + seq);  // > 2^53: must survive as a uint64
  h.frame_id("world");
}

inline msg::Pose pose(double x, double y, double z) {
  msg::Pose p;
  p.position().x(x);
  p.position().y(y);
  p.position().z(z);
  // A unit quaternion, 30 degrees about an oblique axis.
  const double s = std::sin(M_PI / 12) / std::sqrt(3.0);
  p.orientation().x(s);
  p.orientation().y(-s);
  p.orientation().z(s);
  p.orientation().w(std::cos(M_PI / 12));
  return p;
}

/// One message of every top-level type, with the cases a decoder can get wrong: enums other than
/// the first, bounded and unbounded sequences (empty, long), fixed arrays, nested structs,
/// strings (empty, bounded, UTF-8), booleans, negative integers, uint64 above 2^53, REP 117
/// non-finite ranges, -0.0 and float32 values that are not exact decimals.
inline std::vector<Sample> samples() {
  std::vector<Sample> out;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();

  msg::RangeImage image;
  set_header(image.header(), 7);
  image.header().frame_id("sensor");
  image.request_id(42);
  image.width(256);
  image.height(256);
  image.angular_model(msg::kEquidistantCone);
  image.fov_rad(0.6981317007977318);
  image.min_range_m(0.05);
  image.max_range_m(1.5);
  image.ranges_m().resize(256 * 256);
  for (std::size_t i = 0; i < image.ranges_m().size(); ++i) {
    image.ranges_m()[i] = i % 97 == 0 ? nan : i % 89 == 0 ? inf : i % 83 == 0 ? -inf : 0.3f + 0.0001f * (i % 5000);
  }
  image.T_world_sensor(pose(0.4, -0.1, 0.6));
  image.joints_rad({0.1, -0.7, 1.2, -0.0, 0.5, -3.14159});
  add(out, topics::kRangeImage, image);

  msg::ScanRequest scan;
  set_header(scan.header(), 8);
  scan.request_id(std::numeric_limits<std::uint64_t>::max());
  add(out, topics::kScanRequest, scan);

  msg::JointState joints;
  set_header(joints.header(), 7);
  joints.positions_rad({0.1, -0.7, 1.2, 0.0, 0.5, -3.14159});
  joints.velocities_rad_s({0, 0, 0.25, 0, 0, -0.125});
  add(out, topics::kJointState, joints);

  msg::JointTrajectory trajectory;
  set_header(trajectory.header(), 7);
  trajectory.request_id(5);
  trajectory.plan_request_id(4);
  for (int i = 0; i < 40; ++i) {
    msg::TrajectoryPoint p;
    p.positions_rad({0.01 * i, -0.7, 1.2, 0, 0.5, -1});
    p.velocities_rad_s({0.1, 0, 0, 0, 0, 0});
    p.time_from_start_s(0.05 * i);
    trajectory.points().push_back(p);
  }
  add(out, topics::kTrajectory, trajectory);

  msg::MotionResult motion;
  set_header(motion.header(), 7);
  motion.request_id(5);
  motion.outcome(msg::kMotionCollision);
  motion.reason("link 4 touched the cabinet — stopped");  // UTF-8
  motion.final_positions_rad({0.39, -0.7, 1.2, 0, 0.5, -1});
  motion.duration_s(1.95);
  add(out, topics::kMotionResult, motion);

  // A real map delta payload, encoded as the mapping service does.
  map::MapDelta delta;
  delta.base_version = 11;
  delta.new_version = 12;
  for (std::uint32_t i = 0; i < 3000; i += 3) delta.changes.emplace_back(i * 7, i % 2 ? map::Occupancy::kFree : map::Occupancy::kOccupied);
  const auto encoded = map::encode(delta);
  msg::MapDelta map_delta;
  set_header(map_delta.header(), 7);
  map_delta.base_version(11);
  map_delta.new_version(12);
  map_delta.grid().origin_m().x(-1.0);
  map_delta.grid().origin_m().y(-1.0);
  map_delta.grid().origin_m().z(0.0);
  map_delta.grid().voxel_m(0.01);
  map_delta.grid().dims({200, 200, 150});
  map_delta.encoding(msg::kMapEncodingVmd1);
  map_delta.change_count(static_cast<std::uint32_t>(delta.changes.size()));
  map_delta.payload().assign(encoded.begin(), encoded.end());
  add(out, topics::kMapDelta, map_delta);

  msg::MapSnapshot snapshot;
  set_header(snapshot.header(), 7);
  snapshot.version(12);
  snapshot.grid(map_delta.grid());
  snapshot.encoding(msg::kMapEncodingVmd1);
  snapshot.change_count(0);  // an empty payload
  add(out, topics::kMapSnapshot, snapshot);

  msg::RegisteredScan registered;
  set_header(registered.header(), 7);
  registered.status(msg::kRegistrationLowOverlap);
  registered.reason("");
  registered.T_world_sensor(pose(0.41, -0.09, 0.6));
  registered.fitness_rmse_m(0.00123);
  registered.inlier_fraction(0.35);
  registered.model_version(6);
  add(out, topics::kRegisteredScan, registered);

  msg::ModelUpdate model;
  set_header(model.header(), 7);
  model.base_model_version(5);
  model.model_version(6);
  for (std::uint32_t i = 0; i < 500; ++i) {
    msg::ModelPoint p;
    p.id(i * 3);
    p.position_m({0.1f * i, -0.2f, 0.3f});
    p.normal({0.0f, -0.0f, 1.0f});
    model.points().push_back(p);
  }
  add(out, topics::kModelUpdate, model);

  msg::ViewPlanRequest view_request;
  set_header(view_request.header(), 7);
  view_request.request_id(9);
  view_request.map_version(12);
  view_request.model_version(6);
  view_request.method(msg::kMethodUnknownVolume);
  view_request.top_k(20);
  for (int i = 0; i < 3; ++i) {
    msg::ViewTarget t;
    t.position_m().x(0.1 * i);
    t.normal().z(1.0);
    view_request.targets().push_back(t);
  }
  view_request.time_budget_s(0.5);
  view_request.near_position_m().x(0.3);
  view_request.near_radius_m(0.25);
  add(out, topics::kViewPlanRequest, view_request);

  msg::ViewCandidates candidates;
  set_header(candidates.header(), 7);
  candidates.request_id(9);
  candidates.status(msg::kViewPlanOk);
  candidates.map_version(12);
  candidates.model_version(6);
  candidates.target_count(1234);
  candidates.coverage_estimate(0.875);
  for (int i = 0; i < 20; ++i) {
    msg::ViewCandidate c;
    c.T_world_sensor(pose(0.1 * i, 0.2, 0.5));
    c.viewing_axis().z(-1.0);
    c.roll_free(i % 2 == 0);
    c.score(100.0 - i);
    c.target_count(static_cast<std::uint32_t>(300 - i));
    c.overlap_fraction(0.3);
    candidates.candidates().push_back(c);
  }
  candidates.planning_time_s(0.21);
  add(out, topics::kViewCandidates, candidates);

  msg::PlanRequest plan_request;
  set_header(plan_request.header(), 7);
  plan_request.request_id(4);
  plan_request.start_rad({0.1, -0.7, 1.2, 0.0, 0.5, -1.0});
  plan_request.mode(msg::kPlanExploreForViews);
  for (int i = 0; i < 3; ++i) {
    msg::PlanGoal g;
    g.T_world_sensor(pose(0.3, 0.1 * i, 0.5));
    g.roll_free(i == 1);
    plan_request.goals().push_back(g);
  }
  plan_request.map_version(12);
  plan_request.time_budget_s(0.4);
  add(out, topics::kPlanRequest, plan_request);

  msg::PlanResult plan;
  set_header(plan.header(), 7);
  plan.request_id(4);
  plan.status(msg::kPlanNothingToExplore);
  plan.reason("no reachable scan sees unknown space that matters");
  plan.chosen_goal_index(-1);
  plan.goal_T_world_sensor(pose(0.3, 0.0, 0.5));
  plan.trajectory(trajectory.points());
  for (auto failure : {msg::kGoalInUnknown, msg::kGoalNotTried, msg::kGoalNoIk}) {
    msg::GoalResult g;
    g.failure(failure);
    g.reason("why");
    plan.goal_results().push_back(g);
  }
  plan.map_version(12);
  plan.planning_time_s(0.39);
  plan.work_s(0.375);
  add(out, topics::kPlanResult, plan);

  msg::ServiceStatus status;
  set_header(status.header(), 7);
  status.service("mapping");
  status.state(msg::kStateDegraded);
  status.detail("1 input rejected");
  status.last_sequence(7);
  status.map_version(12);
  status.model_version(0);
  status.processed_count(7);
  status.rejected_count(1);
  status.unmatched_inputs(2);
  for (const char* topic : {"vantage/map/delta", "vantage/map/snapshot"}) {
    msg::OutputMatch o;
    o.topic(topic);
    o.matched_readers(3);
    status.outputs().push_back(o);
  }
  for (const char* stage : {"integrate", "encode"}) {
    msg::StageTiming t;
    t.stage(stage);
    t.last_s(0.012);
    t.mean_s(0.0101);
    t.max_s(0.02);
    t.count(7);
    status.stages().push_back(t);
  }
  add(out, topics::kStatus, status);
  return out;
}

}  // namespace vantage::test
