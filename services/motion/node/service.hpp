#pragma once
// vantage_motion as a service of the node runtime: its flags and its start-up.
#include <string_view>

#include "motion_node.hpp"
#include "vantage/node/runtime.hpp"

namespace vantage::motion_node {

struct Service {
  static constexpr std::string_view kName = "motion";
  static constexpr std::string_view kAbout =
      "Vantage motion planner: SBIC-PRM in the partly known workspace, IK goals, exploration";
  static node::CommonHelp help();
  void add_flags(CLI::App& app);
  int run(const node::CommonOptions& common);

  NodeSettings settings = defaults();

 private:
  static NodeSettings defaults();
};

}  // namespace vantage::motion_node
