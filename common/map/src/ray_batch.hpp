#pragma once
// Batched ray marking for the integrator: the free-space segments of a scan are collected first
// and then walked eight (AVX-512F) or four (AVX2) at a time where the CPU has it (one step of
// several rays costs about what one step of one ray costs in scalar code), else one at a time. Both paths run the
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

/// Sets the bit of every voxel of every segment in `words` (brick-ordered positions, fields `f`),
/// walking up to `max_lanes` segments side by side (8: AVX-512F, 4: AVX2, as the CPU has them;
/// 1: scalar). Returns the voxels visited (with repeats), as the sum of traverse_fields' counts.
std::size_t mark_segments(std::span<const Segment> segments, const Eigen::Vector3i& dims, const BitFields& f,
                          std::uint64_t* words, int max_lanes = 8);

/// The lanes mark_segments uses on this CPU for `max_lanes`.
int mark_segments_lanes(int max_lanes);

}  // namespace vantage::map::detail
