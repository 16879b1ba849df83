#pragma once
// vantage_record as a service of the node runtime: its flags and the recording.
//   vantage_record --domain N --run-id R --out DIR [--scene FILE] [--seed S] [--method M] [--topics T ...]
// Writes DIR/run.mcap; SIGINT/SIGTERM write the summary and exit 0.
#include <string>
#include <string_view>
#include <vector>

#include "vantage/node/runtime.hpp"

namespace vantage::recorder::node {

struct Service {
  static constexpr std::string_view kName = "record";
  static constexpr std::string_view kAbout =
      "Vantage recorder: every topic of the run's DDS domain, as it arrives, into one MCAP file";
  static vantage::node::CommonHelp help();
  void add_flags(CLI::App& app);
  int run(const vantage::node::CommonOptions& common);

  std::string file;                 ///< --file: the recording, over --out
  std::string method;               ///< --method, for the metadata
  std::string ready_file;           ///< --ready-file: created once every reader exists
  std::string compression = "zstd"; ///< --compression of the chunks
  std::vector<std::string> topics;  ///< --topics (empty: every topic)
  int flush_ms = 1000;              ///< --flush-ms: the longest a message waits in an unwritten chunk
  int chunk_kb = 1024;              ///< --chunk-kb
  int queue_mb = 512;               ///< --queue-mb: the bound of the queue between DDS and the file
};

}  // namespace vantage::recorder::node
