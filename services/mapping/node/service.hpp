#pragma once
// vantage_mapping as a service of the node runtime: its flags and its start-up.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "vantage/node/runtime.hpp"

namespace vantage::mapping::node {

struct Service {
  static constexpr std::string_view kName = "mapping";
  static constexpr std::string_view kAbout = "Vantage mapping: the workspace map, deltas and snapshots";
  static vantage::node::CommonHelp help();
  void add_flags(CLI::App& app);
  int run(const vantage::node::CommonOptions& common);

  std::string config_file;                      ///< --config: a YAML file with a 'mapping:' section
  std::string map_file;                         ///< --map: the final map file, over --out and the config
  std::optional<std::uint64_t> initial_version; ///< --initial-version: the empty map's version
};

}  // namespace vantage::mapping::node
