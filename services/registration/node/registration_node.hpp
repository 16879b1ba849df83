#pragma once
// The registration process: registers each RangeImage against the object model on the node's
// own thread, publishes RegisteredScan (corrected pose, fitness, status, reason, model version)
// and ModelUpdate, checkpoints the model after every fused scan (so a restart loses nothing that
// was fused), and writes the cloud and mesh at shutdown and on SIGUSR1.
#include <array>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "vantage/core/drop_counter.hpp"
#include "vantage/dds/participant.hpp"
#include "vantage/dds/status_publisher.hpp"
#include "vantage/dds/wait_loop.hpp"
#include "vantage/registration/registrar.hpp"
#include "vantage/registration/surface_output.hpp"
#include "vantage/sensor_model/range_image.hpp"

namespace vantage::registration::node {

struct NodeSettings {
  std::string run_id;                  ///< header run id
  std::filesystem::path out_dir;       ///< <out>/model/: checkpoint, cloud.ply, cloud.pcd, mesh.ply ("" = none)
  ImageFilterSettings filter;          ///< range-image denoising
  MeshSettings mesh;                   ///< surface reconstruction for mesh.ply
  OutlierSettings outliers;            ///< left out of cloud.ply, cloud.pcd and mesh.ply
  /// The robot's padded spheres (world) at the scan's measured joints: returns inside them are
  /// dropped before registration (empty function: none).
  std::function<void(const kinematics::Joints& joints_rad, std::vector<kinematics::Sphere>& out)> robot_spheres;
};

class RegistrationNode {
 public:
  RegistrationNode(dds::Participant& participant, const RegistrarSettings& settings, const NodeSettings& node);
  /// Runs until SIGINT/SIGTERM, then writes the outputs.
  void run();
  void shutdown();
  /// Writes cloud.ply, cloud.pcd and mesh.ply now (logged on failure).
  void write_outputs();
  const Registrar& registrar() const { return registrar_; }
  dds::WaitLoop& loop() { return loop_; }
  /// Waits (each up to `timeout`) until every output writer of this node has matched at least
  /// `count` readers: matching is one-sided (docs/architecture.md), so tests wait on this too.
  bool wait_for_subscribers(std::size_t count, std::chrono::nanoseconds timeout) const {
    return registered_.wait_for_matched(count, timeout) && updates_.wait_for_matched(count, timeout);
  }

 private:
  void on_image(const msg::RangeImage& m);
  void publish(const ProcessOutcome& out);
  void checkpoint();
  void publish_whole_model_to_new_readers();
  std::filesystem::path model_dir() const { return node_.out_dir / "model"; }

  NodeSettings node_;
  Registrar registrar_;
  std::vector<kinematics::Sphere> robot_;  // scratch: the robot's spheres at the current scan
  static constexpr std::size_t kMaxRayTables = 4;
  std::map<std::tuple<int, int, double>, std::unique_ptr<sensor_model::RayTable>> rays_;  // by (w, h, fov)
  DropCounter ray_evictions_;
  dds::Reader<msg::RangeImage> images_;
  dds::Writer<msg::RegisteredScan> registered_;
  dds::Writer<msg::ModelUpdate> updates_;
  dds::WaitLoop loop_;
  dds::StatusPublisher status_;
  std::size_t update_readers_ = 0;  // readers of the model updates matched at the last look
  bool shut_down_ = false;
};

void install_request_signal();

}  // namespace vantage::registration::node
