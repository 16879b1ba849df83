# vantage_nbv settings (all optional; the values here are the defaults). See services/nbv/README.md.
method: paper                   # paper (target cones) | volumetric (information gain) | random
max_version_wait_s: 10          # longest wait for a requested map/model version, s
viewpoint_space:
  radii_m: [0.35, 0.45, 0.55, 0.65]   # position spheres around the ROI centre, m
  position_cells: [32, 32]            # theta x phi per sphere
  orientation_cells: [32, 32]         # theta x phi of the viewing axis
search:
  unknown_blocks: false         # unknown voxels block ranging rays like occupied ones
  target_clearance_m: 0.015     # rays start this far from the target, m
  threads: 0                    # 0 = all cores
  direction_bins: 32            # orientation-cone lookup resolution (per cube face edge)
  silhouette_samples: 64
targets:
  min_jump_m: 0.03
  relative_jump: 0.03
  offset_m: 0.01
  spacing_m: 0.015
  seen_radius_m: 0.01
  max_targets: 20000
  max_misses: 2                 # drop a target after this many scans that should have seen it did not (0: never)
  near_occluder_m: 0.03         # a return this close in front of a target is a miss, not an occluder, m
  frontier_max_misses: 2        # the coverage estimate gives up a frontier voxel after this many such misses (0: never)
  silhouette_targets: false     # a return next to one with none (+Inf) is an occluding edge too (an object against empty space; README)
  silhouette_gap_px: 2          # ... also across this many invalid (grazing) pixels between them, px
normals:
  radius_m: 0.025
  min_neighbors: 6
selection:
  pool: 2000
  max_per_position: 1
  require_overlap: true
  sensor_clearance_m: 0.04      # no candidate from within this distance of known-occupied space, m
  motion_scale_m: 0             # > 0: rank by count * s / (s + distance from the sensor), targets per unit of motion; 0: by count (the paper), m
overlap:
  min_fraction: 0.05
  image_bins: 32
  voxel_m: 0.005
baseline:
  sample_count: 500
  ray_stride: 8
