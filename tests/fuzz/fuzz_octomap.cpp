// The OctoMap reader (read_octomap): the first byte picks .bt (even) or .ot (odd), the rest is
// the file. Read into a small grid so that a file's nodes land in and outside it.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.hpp"
#include "vantage/map/octomap_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto file = vantage::fuzz::scratch_file(data + 1, size - 1, data[0] % 2 == 0 ? "bt" : "ot");
  vantage::map::GridSpec spec;
  spec.origin_m = {0.10, -0.32, 0.0};  // round the bunny of the seeds' run
  spec.dims = {64, 64, 64};
  (void)vantage::map::read_octomap(file, spec);
  return 0;
}
