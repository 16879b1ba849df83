#pragma once
// Batched ray marking for the integrator: the free-space segments of a scan are collected first
// and then walked four at a time in AVX2 lanes where the CPU has it (one step of four rays costs
// about what one step of one ray costs in scalar code), else one at a time. Both paths run the
// same integer walk as detail::traverse_fields, so they mark the same voxels.

#include <cstddef>
#include <cstdint>
#include <span>

#include <Eigen/Core>

#include "dda.hpp"

namespace vantage::map::detail {

/// A segment in grid coordinates, clipped inside the grid (clip_to_grid).
struct Segment {
  double a[3];
  double b[3];
};

/// Sets the bit of every voxel of every segment in `words` (brick-ordered positions, fields `f`).
/// Returns the voxels visited (with repeats), as the sum of traverse_fields' counts.
std::size_t mark_segments(std::span<const Segment> segments, const Eigen::Vector3i& dims, const BitFields& f,
                          std::uint64_t* words, bool allow_simd = true);

/// Whether mark_segments uses the AVX2 lanes on this CPU.
bool mark_segments_vectorised();

}  // namespace vantage::map::detail
