// The robot description loader (ArmModel::from_urdf_string: urdfdom, then the chain checked as an
// ortho-parallel arm with a spherical wrist). Meshes resolve against an empty folder: reading an
// STL costs milliseconds, and mesh files are the mesh readers' business. Its contract: a bad
// description throws vantage::ConfigError; any other exception escaping is a finding.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "vantage/core/error.hpp"
#include "vantage/kinematics/arm_model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view xml(reinterpret_cast<const char*>(data), size);
  try {
    (void)vantage::kinematics::ArmModel::from_urdf_string(xml, "/nonexistent/vantage_fuzz_meshes",
                                                          vantage::geometry::Pose::Identity());
  } catch (const vantage::ConfigError&) {
  }
  return 0;
}
