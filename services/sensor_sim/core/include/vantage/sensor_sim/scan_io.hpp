#pragma once
// One range image on disk, for tests, benchmarks and offline tools:
//   <prefix>.json        sequence, stamp, sensor spec, T_world_sensor (4x4, row-major), joints
//   <prefix>.ranges.f32  width*height float32 ranges, row-major, little endian (REP 117 values)
//   <prefix>.ply         the finite returns as world points (through the image's T_world_sensor)

#include <filesystem>

#include "vantage/core/error.hpp"
#include "vantage/sensor_model/range_image.hpp"

namespace vantage::sensor_sim {

Expected<void> write_scan(const std::filesystem::path& prefix, const sensor_model::RangeImage& image);
/// Reads the .json and .ranges.f32 files back (the .ply is not needed).
Expected<sensor_model::RangeImage> read_scan(const std::filesystem::path& prefix);

}  // namespace vantage::sensor_sim
