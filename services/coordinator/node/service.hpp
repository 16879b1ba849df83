#pragma once
// vantage_coordinator as a service of the node runtime: its flags and the run it leads.
#include <string>
#include <string_view>

#include "vantage/coordinator/coordinator.hpp"
#include "vantage/node/runtime.hpp"

namespace vantage::coordinator {

struct Service {
  static constexpr std::string_view kName = "coordinator";
  static constexpr std::string_view kAbout = "Vantage coordinator: Algorithm 2 (scan, plan views, plan paths, move) over DDS";
  static node::CommonHelp help();
  void add_flags(CLI::App& app);
  int run(const node::CommonOptions& common);

  CoordinatorSettings settings;
  std::string method = "paper";  ///< --method: the view planner
  int max_views = 0;             ///< --max-views (0: the settings' default)
  std::string sensor_name;       ///< --sensor-name, for the report
  bool continue_run = false;     ///< --continue: go on from <out>/run.json (a coordinator started again)
};

}  // namespace vantage::coordinator
