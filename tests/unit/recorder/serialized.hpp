#pragma once
// What the recorder must store for a sample: its bytes as on the wire (dds::to_cdr), for the
// recorder tests' round trips.

#include <gtest/gtest.h>

#include <cstddef>
#include <vector>

#include "vantage/dds/raw.hpp"

namespace vantage::test {

template <typename T>
std::vector<std::byte> serialized(const T& sample) {
  const std::vector<std::uint8_t> cdr = dds::to_cdr(sample);
  EXPECT_FALSE(cdr.empty());
  const auto* begin = reinterpret_cast<const std::byte*>(cdr.data());
  return {begin, begin + cdr.size()};
}

}  // namespace vantage::test
