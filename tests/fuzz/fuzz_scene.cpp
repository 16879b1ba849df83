// The scene YAML loader: the whole text validated as load_scene_setup does (parse_scene_setup),
// and, for a scene that names no mesh file, loaded as load_scene does (its primitives built).
// Mesh files are fuzz_ply's: reading the bunny for every input would cost milliseconds. Relative
// paths resolve against config/scenes/, so the shipped scenes' robots are found. Its contract: a
// bad scene throws vantage::ConfigError; any other exception escaping is a finding.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "vantage/core/error.hpp"
#include "vantage/scene/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view yaml(reinterpret_cast<const char*>(data), size);
  const char* pretend = VANTAGE_FUZZ_SOURCE_DIR "/config/scenes/fuzz_input.yaml";
  try {
    (void)vantage::scene::parse_scene_setup(yaml, pretend);
    if (yaml.find("mesh") == std::string_view::npos) (void)vantage::scene::parse_scene(yaml, pretend);
  } catch (const vantage::ConfigError&) {
  }
  return 0;
}
