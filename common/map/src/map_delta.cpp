#include "vantage/map/map_delta.hpp"

#include <zstd.h>

#include <fmt/format.h>

#include "varint.hpp"
#include "zstd_bounded.hpp"

namespace vantage::map {
namespace {

constexpr std::uint8_t kFlagZstd = 1;

void encode_runs(const MapDelta& delta, std::vector<std::uint8_t>& out) {
  // Runs of consecutive indices with one state: scan rows give long x-runs.
  std::vector<std::uint8_t> runs;
  std::uint64_t n_runs = 0;
  std::uint64_t next = 0;  // index after the previous run
  const auto& c = delta.changes;
  std::size_t i = 0;
  while (i < c.size()) {
    std::size_t j = i + 1;
    while (j < c.size() && c[j].first == c[j - 1].first + 1 && c[j].second == c[i].second) ++j;
    detail::put_varint(runs, c[i].first - next);
    detail::put_varint(runs, (static_cast<std::uint64_t>(j - i - 1) << 2) | static_cast<std::uint8_t>(c[i].second));
    next = static_cast<std::uint64_t>(c[j - 1].first) + 1;
    ++n_runs;
    i = j;
  }
  detail::put_varint(out, n_runs);
  out.insert(out.end(), runs.begin(), runs.end());
}

}  // namespace

std::vector<std::uint8_t> encode(const MapDelta& delta, const EncodeOptions& options) {
  std::vector<std::uint8_t> body;
  detail::put_varint(body, delta.base_version);
  detail::put_varint(body, delta.new_version);
  encode_runs(delta, body);

  std::vector<std::uint8_t> out{'V', 'M', 'D', '1', 0};
  if (options.zstd && body.size() > 64) {
    std::vector<std::uint8_t> z(ZSTD_compressBound(body.size()));
    const std::size_t n = ZSTD_compress(z.data(), z.size(), body.data(), body.size(), options.zstd_level);
    if (!ZSTD_isError(n) && n < body.size()) {
      out[4] = kFlagZstd;
      // Header stays readable without decompressing: versions first, then the frame.
      detail::put_varint(out, delta.base_version);
      detail::put_varint(out, delta.new_version);
      out.insert(out.end(), z.begin(), z.begin() + static_cast<std::ptrdiff_t>(n));
      return out;
    }
  }
  out.insert(out.end(), body.begin(), body.end());
  return out;
}

Expected<DeltaHeader> peek_delta_header(std::span<const std::uint8_t> bytes) {
  detail::Reader r(bytes);
  if (!r.magic("VMD1")) return fail(ErrorCode::kInvalidArgument, "map delta: bad magic");
  const auto flags = r.byte();
  const auto base = r.varint();
  const auto next = r.varint();
  if (!flags || !base || !next) return fail(ErrorCode::kInvalidArgument, "map delta: truncated header");
  if ((*flags & ~kFlagZstd) != 0) return fail(ErrorCode::kInvalidArgument, fmt::format("map delta: unknown flags {}", *flags));
  return DeltaHeader{*base, *next};
}

Expected<MapDelta> decode(std::span<const std::uint8_t> bytes, std::uint64_t voxel_count) {
  detail::Reader r(bytes);
  if (!r.magic("VMD1")) return fail(ErrorCode::kInvalidArgument, "map delta: bad magic");
  const auto flags = r.byte();
  if (!flags || (*flags & ~kFlagZstd) != 0) return fail(ErrorCode::kInvalidArgument, "map delta: bad flags");
  std::vector<std::uint8_t> plain;
  std::span<const std::uint8_t> body = r.rest();
  std::uint64_t outer_base = 0, outer_new = 0;
  if (*flags & kFlagZstd) {
    const auto b = r.varint();
    const auto n = r.varint();
    if (!b || !n) return fail(ErrorCode::kInvalidArgument, "map delta: truncated header");
    outer_base = *b;
    outer_new = *n;
    const auto frame = r.rest();
    const unsigned long long size = ZSTD_getFrameContentSize(frame.data(), frame.size());
    if (size == ZSTD_CONTENTSIZE_ERROR || size == ZSTD_CONTENTSIZE_UNKNOWN)
      return fail(ErrorCode::kInvalidArgument, "map delta: bad zstd frame");
    auto decompressed = detail::decompress_exact(frame, size, kMaxDeltaRunBytes, "map delta");
    if (!decompressed) return std::unexpected(decompressed.error());
    plain = std::move(*decompressed);
    body = plain;
  }
  detail::Reader b(body);
  const auto base = b.varint();
  const auto next = b.varint();
  const auto n_runs = b.varint();
  if (!base || !next || !n_runs) return fail(ErrorCode::kInvalidArgument, "map delta: truncated");
  if ((*flags & kFlagZstd) && (*base != outer_base || *next != outer_new))
    return fail(ErrorCode::kInvalidArgument, "map delta: header and body versions differ");
  if (*n_runs > body.size()) return fail(ErrorCode::kInvalidArgument, "map delta: run count exceeds payload");
  MapDelta d{*base, *next, {}};
  std::uint64_t pos = 0;
  for (std::uint64_t k = 0; k < *n_runs; ++k) {
    const auto gap = b.varint();
    const auto ls = b.varint();
    if (!gap || !ls) return fail(ErrorCode::kInvalidArgument, "map delta: truncated run");
    const std::uint8_t state = static_cast<std::uint8_t>(*ls & 3u);
    const std::uint64_t len = (*ls >> 2) + 1;
    if (state > 2) return fail(ErrorCode::kInvalidArgument, fmt::format("map delta: bad state {}", state));
    // Checked before adding: a gap or length near 2^64 must not wrap round to a small index.
    if (*gap > 0xffffffffull - pos || len > 0xffffffffull - (pos + *gap))
      return fail(ErrorCode::kInvalidArgument, "map delta: index overflow");
    const std::uint64_t start = pos + *gap;
    if (start + len > voxel_count) {
      return fail(ErrorCode::kInvalidArgument,
                  fmt::format("map delta: a run ends at voxel {}, beyond the grid's {}", start + len, voxel_count));
    }
    if (d.changes.size() + len > kMaxDeltaChanges) return fail(ErrorCode::kInvalidArgument, "map delta: too many changes");
    for (std::uint64_t i = 0; i < len; ++i)
      d.changes.emplace_back(static_cast<std::uint32_t>(start + i), static_cast<Occupancy>(state));
    pos = start + len;
  }
  if (!b.done()) return fail(ErrorCode::kInvalidArgument, "map delta: trailing bytes");
  return d;
}

}  // namespace vantage::map
