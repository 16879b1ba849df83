#pragma once
// vantage_sensor_sim as a service of the node runtime: its flags and its start-up.
//   DDS mode:  vantage_sensor_sim --scene bunny [--domain N] [--run-id R] [--seed S]
//   File mode: vantage_sensor_sim --scene bunny --joints-deg "0,-30,40,0,50,0" --write-scan out/scan0
//              (one scan, no DDS; --repeat N times the scan and prints the figures)
#include <string>
#include <string_view>

#include "sensor_sim_node.hpp"
#include "vantage/node/runtime.hpp"

namespace vantage::sensor_sim::node {

struct Service {
  static constexpr std::string_view kName = "sensor_sim";
  static constexpr std::string_view kAbout = "Vantage simulated range scanner (256x256, URG-04LX model)";
  static vantage::node::CommonHelp help();
  void add_flags(CLI::App& app);
  int run(const vantage::node::CommonOptions& common);

  NodeSettings settings;
  bool no_noise = false;     ///< --no-noise
  std::string joints_deg;    ///< file mode: --joints-deg, the true joints
  std::string reported_deg;  ///< file mode: --reported-joints-deg
  std::string write_prefix;  ///< file mode: --write-scan
  int repeat = 1;            ///< file mode: --repeat
};

}  // namespace vantage::sensor_sim::node
