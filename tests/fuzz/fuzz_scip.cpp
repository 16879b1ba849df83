// The SCIP 2.0 line parsers, both ends. Host side: the stream fed to ReplyParser in pieces (the
// first byte sets their size, as reads split it), and each reply decoded as the driver would
// (key:value pairs, device parameters, scan data). Device side: the same bytes as host commands
// (CommandSplitter, parse_command, parse_measure), as the emulator reads them.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "vantage/scip/protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  namespace scip = vantage::scip;
  const std::size_t piece = data[0] % 32 + 1;
  const std::string_view bytes(reinterpret_cast<const char*>(data + 1), size - 1);

  scip::ReplyParser parser;
  for (std::size_t at = 0; at < bytes.size(); at += piece) {
    parser.feed(bytes.substr(at, std::min(piece, bytes.size() - at)));
    while (auto reply = parser.next()) {
      (void)scip::status_ok(reply->code, reply->status);
      (void)scip::status_meaning(reply->code, reply->status);
      (void)scip::key_values(*reply);
      (void)scip::parse_parameters(*reply);
      (void)scip::decode_scan(*reply);
    }
  }

  scip::CommandSplitter splitter;
  splitter.feed(bytes);
  while (auto line = splitter.next()) {
    (void)scip::echo_code(*line);
    auto command = scip::parse_command(*line);
    if (!command) continue;
    (void)scip::parse_measure(*command, 1080);
    (void)scip::decode(command->params);
  }
  return 0;
}
