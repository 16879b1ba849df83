#pragma once
// vantage_arm_sim as a service of the node runtime: its flags and its start-up.
//   DDS mode:  vantage_arm_sim --scene bunny [--domain N] [--run-id R] [--seed S] [--time-scale 1]
//              vantage_arm_sim --robot large_6r        (no scene: an empty world, base at the origin)
//   One move, no DDS: vantage_arm_sim --scene bunny --move-to-deg "30,-20,40,0,60,0" [--duration 3]
//              (straight joint-space move from the initial joints; prints the outcome)
#include <string>
#include <string_view>

#include "arm_sim_node.hpp"
#include "vantage/node/runtime.hpp"

namespace vantage::arm_sim::node {

struct Service {
  static constexpr std::string_view kName = "arm_sim";
  static constexpr std::string_view kAbout = "Vantage simulated 6-DOF arm (ground-truth collision checks, encoder model)";
  static vantage::node::CommonHelp help();
  void add_flags(CLI::App& app);
  int run(const vantage::node::CommonOptions& common);

  ArmSimSettings settings;
  NodeSettings node_settings;
  std::string robot;        ///< --robot: without a scene, a built-in arm or a URDF (empty world)
  std::string initial_deg;  ///< --initial-deg
  std::string move_deg;     ///< --move-to-deg: one move without DDS
  double duration_s = 0.0;  ///< --duration of that move (0: as fast as the limits allow)
  bool no_encoder_error = false;
};

}  // namespace vantage::arm_sim::node
