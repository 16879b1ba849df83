#pragma once
// What vantage_launch checks before it starts any process: the scene (with the loaders every
// service uses, so a scene the launcher accepts is one the services accept), the arm's start, the
// output folder and the DDS domain. Each check throws vantage::ConfigError with the message the
// user sees: the file, key or flag, the value, and the reason.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "vantage/core/error.hpp"

namespace vantage::launch {

/// The scene file for `--scene` (a name under config/scenes or a path). A folder, or a name that
/// is no scene (the message lists the scenes there), is refused.
std::filesystem::path find_scene(const std::string& scene_arg);

/// Loads the scene with its meshes and builds its arm as the services do (scene::load_scene,
/// robot::make_arm) and checks the arm's start (robot::check_scene_start: within the joint limits,
/// touching nothing). Returns the scene's name.
std::string check_scene(const std::filesystem::path& scene_file);

/// The run folder: `--out` as given, or runs/<run_id> (runs/<run_id>-2, ... when taken). Refuses a
/// path that is a file or cannot be created, and a folder that is not empty: an earlier run's folder
/// only with `resume` (and only a run of the same scene, with a model checkpoint to resume from).
/// Creates nothing.
std::filesystem::path choose_out(const std::string& out_arg, bool resume, const std::string& scene_name,
                                 const std::string& run_id);

/// Creates the run folder and its logs/ (the first thing the launcher writes).
void create_out(const std::filesystem::path& out_dir);

/// The DDS domain: `requested` (reserved on this host; refused when another run or test holds it),
/// or one no other run on this host holds when `requested` < 0.
int choose_domain(int requested);

/// The last `lines` lines of a log file (empty when it cannot be read).
std::vector<std::string> tail(const std::filesystem::path& file, std::size_t lines);

}  // namespace vantage::launch
