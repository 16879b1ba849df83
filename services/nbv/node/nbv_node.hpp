#pragma once
// The nbv process: keeps a map replica (MapDelta/MapSnapshot), the object model (ModelUpdate) and
// the target set (RangeImage + RegisteredScan corrected pose), and answers ViewPlanRequest with
// ViewCandidates for exactly the requested map and model versions.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>

#include <vantage/msg/map.h>
#include <vantage/msg/model.h>
#include <vantage/msg/nbv.h>
#include <vantage/msg/sensor.h>

#include "vantage/core/drop_counter.hpp"
#include "vantage/dds/participant.hpp"
#include "vantage/dds/status_publisher.hpp"
#include "vantage/dds/wait_loop.hpp"
#include "vantage/map/map_replica.hpp"
#include "vantage/nbv/coverage.hpp"
#include "vantage/nbv/planner.hpp"
#include "vantage/scene/scene.hpp"
#include "vantage/sensor_model/scan_journal.hpp"

namespace vantage::nbv_node {

struct NodeSettings {
  nbv::PlannerSettings planner;
  nbv::TargetSettings targets;
  double max_version_wait_s = 10.0;  ///< a request for a version not yet held waits at most this (and its time budget)
  std::size_t max_pending_images = 16;  ///< range images kept while their RegisteredScan is awaited
  /// RegisteredScans kept while their range image is awaited (docs/bounds.md; the oldest dropped).
  std::size_t max_pending_registrations = 64;
  /// Requests waiting for a version (docs/bounds.md): one more is refused at once with
  /// kViewPlanVersionUnavailable, counted and logged. A run has one requester waiting at a time.
  std::size_t max_pending_requests = 32;
  bool reachable_positions_only = true; ///< disable viewpoint positions the arm cannot look at the ROI from
  /// Every scan turned into targets is appended here (empty: none); an nbv started again over an
  /// existing journal takes its scans in again first, and has the targets it had.
  std::filesystem::path journal_file;
  std::string run_id;
};

/// Reads the optional nbv settings file (services/nbv/nbv.yaml format); throws ConfigError.
NodeSettings load_settings(const std::filesystem::path& file);

class NbvNode {
 public:
  NbvNode(dds::Participant& participant, const scene::SceneSetup& setup, const NodeSettings& settings);
  /// Runs until SIGINT/SIGTERM.
  void run();
  /// Waits (each up to `timeout`) until every output writer of this node has matched at least
  /// `count` readers: matching is one-sided (docs/architecture.md), so tests wait on this too.
  bool wait_for_subscribers(std::size_t count, std::chrono::nanoseconds timeout) const {
    return candidates_.wait_for_matched(count, timeout);
  }
  /// View plan requests this node has taken off its reader (answered, refused or waiting): a test
  /// waits on it before sending more than the reader's history holds.
  std::uint64_t requests_taken() const { return requests_taken_.load(); }

 private:
  struct Pending {
    msg::ViewPlanRequest request;
    std::chrono::steady_clock::time_point deadline;
  };
  void on_range_image(msg::RangeImage&& image);
  void on_registered(msg::RegisteredScan&& scan);
  void on_model(msg::ModelUpdate&& update);
  void on_delta(msg::MapDelta&& delta);
  void on_snapshot(msg::MapSnapshot&& snapshot);
  void on_request(msg::ViewPlanRequest&& request);
  void process_ready_scans();
  /// The scan's targets from its image and registered pose (the journal's restore calls it too).
  void add_to_targets(const sensor_model::RangeImage& image, const geometry::Pose& T_world_sensor);
  void count_frontier_looks();
  void restore_or_start_journal();
  void serve_pending();
  /// nullopt: answerable now; else the reason it is not (yet).
  std::optional<std::string> not_ready(const msg::ViewPlanRequest& request, bool& never) const;
  void answer(const msg::ViewPlanRequest& request);
  /// `log`: false for a refusal at a bound, which logs sparingly itself.
  void reply(const msg::ViewPlanRequest& request, msg::ViewPlanStatus status, const std::string& reason,
             msg::ViewCandidates&& out, bool log = true);
  nbv::CoverageEstimate coverage_estimate() const;

  dds::Participant& participant_;
  scene::SceneSetup setup_;
  NodeSettings settings_;
  dds::Reader<msg::RangeImage> images_;
  dds::Reader<msg::RegisteredScan> registered_;
  dds::Reader<msg::ModelUpdate> models_;
  dds::Reader<msg::MapDelta> deltas_;
  dds::Reader<msg::MapSnapshot> snapshots_;
  dds::Reader<msg::ViewPlanRequest> requests_;
  dds::Writer<msg::ViewCandidates> candidates_;
  dds::StatusPublisher status_;
  dds::WaitLoop loop_;

  map::MapReplica replica_;
  std::unordered_map<std::uint32_t, Eigen::Vector3f> model_;  // by model point id
  std::uint64_t model_version_ = 0;
  std::uint64_t model_gaps_ = 0;
  std::map<std::uint64_t, sensor_model::RangeImage> images_by_seq_;
  std::map<std::uint64_t, geometry::Pose> registered_pose_by_seq_;
  std::uint64_t targets_model_version_ = 0;   // model version of the last RegisteredScan whose scan was processed
  std::uint64_t max_registered_model_version_ = 0;
  std::uint64_t last_processed_seq_ = 0;      // highest scan sequence turned into targets
  std::optional<Eigen::Vector3d> sensor_position_m_;  // where the last scan turned into targets was taken
  std::map<std::uint64_t, std::uint64_t> pending_model_version_;  // scan sequence -> model version of its registration
  std::unique_ptr<sensor_model::RayTable> rays_;
  std::unique_ptr<nbv::TargetSet> targets_;
  // The scans taken in since the last answer: their looks at the frontier are counted when the
  // map holds them (at the answer, which waits for the request's map version), so that the
  // estimate does not depend on whether a map delta came before or after its scan.
  static constexpr std::size_t kMaxUnlookedScans = 64;
  std::deque<std::pair<sensor_model::RangeImage, geometry::Pose>> unlooked_;
  nbv::FrontierLooks looks_;
  std::unique_ptr<nbv::NbvPlanner> planner_;
  std::optional<sensor_model::ScanJournal> journal_;
  std::deque<Pending> pending_;
  DropCounter refused_;               // requests refused because pending_ was full
  DropCounter dropped_registrations_; // registrations whose image never came, dropped at the bound
  std::atomic<std::uint64_t> requests_taken_{0};
};

}  // namespace vantage::nbv_node
