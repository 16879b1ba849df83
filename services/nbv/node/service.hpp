#pragma once
// vantage_nbv as a service of the node runtime: its flags and its start-up.
#include <string>
#include <string_view>

#include "vantage/node/runtime.hpp"

namespace vantage::nbv_node {

struct Service {
  static constexpr std::string_view kName = "nbv";
  static constexpr std::string_view kAbout = "Vantage nbv: the paper's NBV search over the 5-D viewpoint space, and baselines";
  static node::CommonHelp help();
  void add_flags(CLI::App& app);
  int run(const node::CommonOptions& common);

  std::string config_file;  ///< --config: nbv settings YAML (services/nbv/nbv.yaml format)
  std::string method;       ///< --method: the default method when a request does not say
};

}  // namespace vantage::nbv_node
