// The scene YAML loader (parse_scene, what load_scene runs on a file's text). Relative paths
// resolve against config/scenes/, so the shipped scenes' meshes and robots load. Its contract: a
// bad scene throws vantage::ConfigError; any other exception escaping is a finding.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "vantage/core/error.hpp"
#include "vantage/scene/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view yaml(reinterpret_cast<const char*>(data), size);
  try {
    (void)vantage::scene::parse_scene(yaml, VANTAGE_FUZZ_SOURCE_DIR "/config/scenes/fuzz_input.yaml");
  } catch (const vantage::ConfigError&) {
  }
  return 0;
}
