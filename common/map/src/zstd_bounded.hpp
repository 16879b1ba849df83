#pragma once
// zstd decompression for the delta and snapshot decoders that trusts no size a frame declares: the
// buffer grows with what the frame really holds, so a few bytes declaring gigabytes allocate
// nothing of the kind (docs/bounds.md).

#include <zstd.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "vantage/core/error.hpp"

namespace vantage::map::detail {

/// The content of the single zstd frame `frame`, which must be exactly `declared` bytes (its
/// header's content size) and at most `max_bytes`; nothing may follow the frame.
inline Expected<std::vector<std::uint8_t>> decompress_exact(std::span<const std::uint8_t> frame, std::uint64_t declared,
                                                           std::uint64_t max_bytes, const std::string& what) {
  if (declared > max_bytes) {
    return fail(ErrorCode::kInvalidArgument, what + ": zstd frame declares " + std::to_string(declared) +
                                                 " bytes, more than the " + std::to_string(max_bytes) + " allowed");
  }
  std::unique_ptr<ZSTD_DCtx, decltype(&ZSTD_freeDCtx)> ctx(ZSTD_createDCtx(), &ZSTD_freeDCtx);
  if (!ctx) return fail(ErrorCode::kFailed, what + ": no zstd context");
  std::vector<std::uint8_t> out(static_cast<std::size_t>(std::min<std::uint64_t>(declared, 1u << 20)));
  ZSTD_inBuffer in{frame.data(), frame.size(), 0};
  std::size_t produced = 0;
  for (;;) {
    ZSTD_outBuffer o{out.data(), out.size(), produced};
    const std::size_t ret = ZSTD_decompressStream(ctx.get(), &o, &in);
    if (ZSTD_isError(ret)) return fail(ErrorCode::kInvalidArgument, what + ": zstd decode failed: " + ZSTD_getErrorName(ret));
    produced = o.pos;
    if (ret == 0) break;  // the frame is complete
    if (produced == out.size()) {
      if (out.size() >= declared) return fail(ErrorCode::kInvalidArgument, what + ": zstd frame holds more than it declares");
      out.resize(static_cast<std::size_t>(std::min<std::uint64_t>(declared, 2 * out.size())));
    } else if (in.pos == in.size) {
      return fail(ErrorCode::kInvalidArgument, what + ": zstd frame cut short");
    }
  }
  if (produced != declared) return fail(ErrorCode::kInvalidArgument, what + ": zstd frame holds less than it declares");
  if (in.pos != in.size) return fail(ErrorCode::kInvalidArgument, what + ": bytes after the zstd frame");
  return out;
}

}  // namespace vantage::map::detail
