#pragma once
// vantage_registration as a service of the node runtime: its flags and its start-up.
#include <string>
#include <string_view>

#include "vantage/node/runtime.hpp"

namespace vantage::registration::node {

struct Service {
  static constexpr std::string_view kName = "registration";
  static constexpr std::string_view kAbout = "Vantage registration: ICP against the object model, fusion, mesh output";
  static vantage::node::CommonHelp help();
  void add_flags(CLI::App& app);
  int run(const vantage::node::CommonOptions& common);

  std::string policy = "hold_back";  ///< --on-failure
  double voxel_m = 0.003;            ///< --voxel: the model's voxel edge, m
};

}  // namespace vantage::registration::node
