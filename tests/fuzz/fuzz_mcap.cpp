// The MCAP reader: open (indexed, or the recovery scan of a file without footer), every message,
// metadata and attachment read back, and verify() over the same bytes.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.hpp"
#include "vantage/mcap/reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = vantage::fuzz::scratch_file(data, size, "mcap");
  // Bounds far below the defaults: a fuzzed length must be refused, not allocated.
  vantage::mcap::ReaderOptions options;
  options.max_chunk_uncompressed_bytes = 64u << 20;
  options.max_record_bytes = 64u << 20;
  if (auto reader = vantage::mcap::Reader::open(file, options)) {
    std::uint64_t bytes = 0;
    (void)reader->read_messages([&](const vantage::mcap::MessageView& m) {
      bytes += m.data.size();
      return true;
    });
    (void)reader->read_all_metadata();
    for (const auto& index : reader->attachment_indexes()) (void)reader->read_attachment(index);
    for (const auto& index : reader->metadata_indexes()) (void)reader->read_metadata(index);
  }
  vantage::mcap::VerifyOptions verify;
  verify.allow_truncated = true;
  verify.max_chunk_uncompressed_bytes = 64u << 20;
  (void)vantage::mcap::verify(file, verify);
  return 0;
}
