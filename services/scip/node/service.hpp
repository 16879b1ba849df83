#pragma once
// vantage_scip as a service of the node runtime: its flags and its start-up.
//   vantage_scip --scene bunny --sensor-address tcp://192.168.0.10:10940 [--domain N] [--run-id R] [--lines 256]
//   vantage_scip --scene bunny --sensor-address serial:///dev/ttyACM0
#include <string>
#include <string_view>

#include "scip_node.hpp"
#include "vantage/node/runtime.hpp"

namespace vantage::scip::node {

struct Service {
  static constexpr std::string_view kName = "scip";
  static constexpr std::string_view kAbout = "Vantage hardware sensor: a Hokuyo line scanner on SCIP 2.0, swept by joint 6";
  static vantage::node::CommonHelp help();
  void add_flags(CLI::App& app);
  int run(const vantage::node::CommonOptions& common);

  NodeSettings settings;
  std::string address;           ///< --sensor-address: tcp://HOST:PORT or serial:///dev/tty...
  double reply_timeout_s = 1.0;  ///< --reply-timeout of one command
};

}  // namespace vantage::scip::node
