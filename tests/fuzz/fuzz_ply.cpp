// The PLY reader: as a cloud (read_ply) and as a mesh (read_ply_mesh).
#include <cstddef>
#include <cstdint>

#include "fuzz_util.hpp"
#include "vantage/scene/cloud_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = vantage::fuzz::scratch_file(data, size, "ply");
  (void)vantage::scene::read_ply(file);
  (void)vantage::scene::read_ply_mesh(file);
  return 0;
}
