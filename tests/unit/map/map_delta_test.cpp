#include <gtest/gtest.h>

#include <random>

#include "vantage/map/map_delta.hpp"

using namespace vantage;
using namespace vantage::map;

namespace {

MapDelta random_delta(std::mt19937& rng, std::size_t n_max) {
  MapDelta d;
  d.base_version = rng() % 1000;
  d.new_version = d.base_version + 1 + rng() % 3;
  std::uint32_t idx = rng() % 50;
  const std::size_t n = rng() % n_max;
  for (std::size_t i = 0; i < n; ++i) {
    d.changes.emplace_back(idx, static_cast<Occupancy>(rng() % 3));
    // Mostly consecutive (runs), sometimes jumps.
    idx += (rng() % 4 == 0) ? 1 + rng() % 5000 : 1;
  }
  return d;
}

bool equal(const MapDelta& a, const MapDelta& b) {
  return a.base_version == b.base_version && a.new_version == b.new_version && a.changes == b.changes;
}

}  // namespace

TEST(MapDelta, RoundTripManySeedsWithAndWithoutZstd) {
  for (std::uint32_t seed = 0; seed < 200; ++seed) {
    std::mt19937 rng(seed);
    const MapDelta d = random_delta(rng, seed % 10 == 0 ? 20000 : 300);
    for (const bool z : {false, true}) {
      const auto bytes = encode(d, EncodeOptions{z, 1});
      const auto back = decode(bytes);
      ASSERT_TRUE(back) << back.error().describe();
      EXPECT_TRUE(equal(d, *back)) << "seed " << seed << " zstd " << z;
      const auto h = peek_delta_header(bytes);
      ASSERT_TRUE(h);
      EXPECT_EQ(h->base_version, d.base_version);
      EXPECT_EQ(h->new_version, d.new_version);
    }
  }
}

TEST(MapDelta, RunsAreCompact) {
  MapDelta d{3, 4, {}};
  for (std::uint32_t i = 1000; i < 101000; ++i) d.changes.emplace_back(i, Occupancy::kFree);
  const auto bytes = encode(d, EncodeOptions{false, 1});
  EXPECT_LT(bytes.size(), 20u);  // one run
  const auto back = decode(bytes);
  ASSERT_TRUE(back);
  EXPECT_TRUE(equal(d, *back));
}

TEST(MapDelta, EmptyDeltaRoundTrips) {
  const MapDelta d{7, 8, {}};
  const auto back = decode(encode(d));
  ASSERT_TRUE(back);
  EXPECT_TRUE(equal(d, *back));
}

TEST(MapDelta, MalformedInputIsRejected) {
  std::mt19937 rng(5);
  const MapDelta d = random_delta(rng, 2000);
  for (const bool z : {false, true}) {
    const auto bytes = encode(d, EncodeOptions{z, 1});
    // Every truncation fails cleanly (no crash, no partial result).
    for (std::size_t n = 0; n + 1 < bytes.size(); n += 1 + bytes.size() / 97) {
      const auto r = decode(std::span<const std::uint8_t>(bytes.data(), n));
      EXPECT_FALSE(r) << "truncated to " << n << " of " << bytes.size();
    }
    auto bad_magic = bytes;
    bad_magic[0] = 'X';
    EXPECT_FALSE(decode(bad_magic));
    auto bad_flags = bytes;
    bad_flags[4] = 0x80;
    EXPECT_FALSE(decode(bad_flags));
  }
  // State 3 is not a state.
  std::vector<std::uint8_t> raw{'V', 'M', 'D', '1', 0, 1, 2, 1, 0, 3};
  EXPECT_FALSE(decode(raw));
  raw.back() = 2;
  EXPECT_TRUE(decode(raw));
}

namespace {

void put_varint(std::vector<std::uint8_t>& out, std::uint64_t v) {
  for (; v >= 0x80; v >>= 7) out.push_back(static_cast<std::uint8_t>(v | 0x80));
  out.push_back(static_cast<std::uint8_t>(v));
}

// A zstd frame whose header declares `declared` content bytes (8-byte field, single segment) but
// whose one RLE block holds 10 bytes of 0.
std::vector<std::uint8_t> lying_zstd_frame(std::uint64_t declared) {
  std::vector<std::uint8_t> f{0x28, 0xB5, 0x2F, 0xFD, 0xE0};
  for (int i = 0; i < 8; ++i) f.push_back(static_cast<std::uint8_t>(declared >> (8 * i)));
  const std::uint32_t block = 1u | (1u << 1) | (10u << 3);  // last block, RLE, 10 bytes
  f.insert(f.end(), {static_cast<std::uint8_t>(block), static_cast<std::uint8_t>(block >> 8),
                     static_cast<std::uint8_t>(block >> 16), 0});
  return f;
}

std::vector<std::uint8_t> zstd_delta(const std::vector<std::uint8_t>& frame) {
  std::vector<std::uint8_t> d{'V', 'M', 'D', '1', 1};
  put_varint(d, 1);
  put_varint(d, 2);
  d.insert(d.end(), frame.begin(), frame.end());
  return d;
}

}  // namespace

// A frame's declared size is not trusted: 2 GiB declared and 10 bytes held used to allocate (and
// zero) 2 GiB before zstd said the frame was short. Now a declared size beyond 256 MiB is refused
// at once, and below it the run list grows with what the frame holds (100 MiB declared: 1 MiB
// allocated, then zstd finds the frame short). The fuzz target's -malloc_limit_mb checks the
// allocation; here, the refusals.
TEST(MapDelta, ZstdFrameDeclaringMoreThanItHoldsIsRefused) {
  const auto short_frame = decode(zstd_delta(lying_zstd_frame(std::uint64_t{100} << 20)));
  ASSERT_FALSE(short_frame);
  EXPECT_NE(short_frame.error().message.find("map delta: zstd"), std::string::npos) << short_frame.error().message;
  const auto two_gib = decode(zstd_delta(lying_zstd_frame(std::uint64_t{1} << 31)));
  ASSERT_FALSE(two_gib);
  EXPECT_NE(two_gib.error().message.find("more than the 268435456 allowed"), std::string::npos) << two_gib.error().message;
  const auto too_big = decode(zstd_delta(lying_zstd_frame(std::uint64_t{1} << 40)));
  ASSERT_FALSE(too_big);
  EXPECT_NE(too_big.error().message.find("more than the 268435456 allowed"), std::string::npos) << too_big.error().message;
}

// A gap near 2^64 used to wrap the index round to 0: a second change of voxel 0 after voxel 0,
// unsorted, was accepted.
TEST(MapDelta, GapThatWrapsTheIndexIsRefused) {
  std::vector<std::uint8_t> raw{'V', 'M', 'D', '1', 0};
  put_varint(raw, 1);  // base
  put_varint(raw, 2);  // new
  put_varint(raw, 2);  // runs
  put_varint(raw, 0);  // run 1: voxel 0 ...
  put_varint(raw, 1);  // ... length 1, free
  put_varint(raw, ~std::uint64_t{0});  // run 2: gap 2^64 - 1 from index 1
  put_varint(raw, 1);
  const auto r = decode(raw);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("index overflow"), std::string::npos) << r.error().message;
}

// Runs past the grid a replica decodes for are refused as they are read: these 49 bytes (found by
// tests/fuzz: fuzz_map_delta, a timeout) decoded to 32 Mi changes, 256 MB, before any check.
TEST(MapDelta, RunsPastTheGridAreRefusedBeforeTheyAreExpanded) {
  std::vector<std::uint8_t> raw{'V', 'M', 'D', '1', 0};
  put_varint(raw, 1);
  put_varint(raw, 2);
  put_varint(raw, 1);                        // one run ...
  put_varint(raw, 0);
  put_varint(raw, (std::uint64_t{1} << 27) << 2);  // ... of 2^27 + 1 free voxels
  const auto r = decode(raw, 32 * 32 * 32);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("beyond the grid's 32768"), std::string::npos) << r.error().message;
  // Without a grid, the cap on changes refuses it.
  const auto unbounded = decode(raw);
  ASSERT_FALSE(unbounded);
  EXPECT_NE(unbounded.error().message.find("beyond the grid's"), std::string::npos) << unbounded.error().message;
}
