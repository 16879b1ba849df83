#pragma once
// The mapping process: integrates each RangeImage (at registration's corrected pose when
// configured), publishes the MapDelta of each update and MapSnapshots (durable) periodically, at
// start and on SIGUSR1, reports per-scan timing in its status, and writes the map as an OctoMap
// file on shutdown and on SIGUSR1. All work runs on the node's wait loop thread.

#include <array>
#include <span>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "vantage/dds/participant.hpp"
#include "vantage/dds/status_publisher.hpp"
#include "vantage/dds/wait_loop.hpp"
#include "vantage/mapping/mapping_core.hpp"

namespace vantage::mapping::node {

struct NodeSettings {
  std::string run_id;                 ///< header run id
  std::filesystem::path final_map;    ///< written on shutdown and SIGUSR1 ("" = none)
};

class MappingNode {
 public:
  MappingNode(dds::Participant& participant, MappingCore& core, const NodeSettings& settings);
  /// Runs until SIGINT/SIGTERM, then publishes a last snapshot and writes the final map.
  void run();
  void shutdown();
  dds::WaitLoop& loop() { return loop_; }
  /// Waits (each up to `timeout`) until every output writer of this node has matched at least
  /// `count` readers: matching is one-sided (docs/architecture.md), so tests wait on this too.
  bool wait_for_subscribers(std::size_t count, std::chrono::nanoseconds timeout) const {
    return deltas_.wait_for_matched(count, timeout) && snapshots_.wait_for_matched(count, timeout);
  }
  std::uint64_t scans_integrated() const { return integrated_; }

  /// Seeds the robot's volume at `joints_rad` (and `extra`, above `above`: see start_seed) as
  /// free and publishes the delta.
  void seed(const kinematics::Joints& joints_rad, std::span<const map::Sphere> extra = {},
            const std::optional<map::ScanIntegrator::HalfSpace>& above = std::nullopt);
  /// Appends every scan integrated from now on to `journal` (before its delta is published), so
  /// that a mapping process started again has this map (scan_journal.hpp).
  void set_journal(ScanJournal journal) { journal_ = std::move(journal); }
  /// Publishes the current map as a snapshot now.
  void publish_snapshot();
  /// Writes the map file now (logged on failure).
  void write_map();

 private:
  void on_image(const msg::RangeImage& m);
  void on_registered(const msg::RegisteredScan& m);
  void process_ready();
  void publish_update(const UpdateOutcome& u);

  MappingCore& core_;
  NodeSettings settings_;
  PoseSync sync_;
  dds::Reader<msg::RangeImage> images_;
  dds::Reader<msg::RegisteredScan> registered_;
  dds::Writer<msg::MapDelta> deltas_;
  dds::Writer<msg::MapSnapshot> snapshots_;
  dds::WaitLoop loop_;
  dds::StatusPublisher status_;
  std::uint64_t integrated_ = 0, rejected_ = 0;
  bool shut_down_ = false;
  std::optional<ScanJournal> journal_;
};

/// Installs a SIGUSR1 handler; the node polls it to publish a snapshot and write the map.
void install_request_signal();

}  // namespace vantage::mapping::node
