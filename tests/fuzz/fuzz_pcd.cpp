// The PCD reader (read_pcd).
#include <cstddef>
#include <cstdint>

#include "fuzz_util.hpp"
#include "vantage/scene/cloud_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = vantage::fuzz::scratch_file(data, size, "pcd");
  (void)vantage::scene::read_pcd(file);
  return 0;
}
