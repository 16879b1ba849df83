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
