# The paper's experiment: a chair (four legs, seat 0.45 m high, back) in a workspace with
# obstacles, scanned by a larger 6R arm ("large_6r", KR16-like, ~1.6 m reach) that can reach under
# the seat (the paper's Figure 4). The chair stands 1.45 m out: nearer, the forearm must slope down
# through the seat to put the sensor under it (at 1.05 m no upward view more than ~2 cm inside the
# front edge is collision-free); here the forearm comes in nearly level below the seat, and upward
# views are free out to its centre (scene_robot_test). Views from behind the chair are then out of reach.
# Format: docs/scenes.md. World: z up, metres; the robot base at the origin.
name: chair
description: chair from primitives, large 6R arm, a cabinet, a column and a box nearby

workspace:                      # 2.56 m cube at 1 cm, shifted to hold the arm's front half, the chair and the crate
  origin_m: [-0.45, -1.28, -0.04]
  size_m: 2.56
  voxel_m: 0.01

roi:                            # from 7 mm above the floor (z 0.006 .. 0.91), and clear of the cabinet's
  center_m: [1.45, 0.0, 0.458]  # side at y 0.27: neither is modelled as chair, nor draws views
  half_extents_m: [0.28, 0.25, 0.452]
  # Viewing spheres: on the smallest, views between the legs sit 0.15-0.25 m below the seat's
  # underside, where the wrist clears the floor (on the NBV's default 0.35 m sphere they sit
  # 0.05-0.15 m above the floor, and most of their arm configurations touch it).
  view_radii_m: [0.25, 0.38, 0.51, 0.64]

object:
  name: chair                   # parts placed in the chair frame: origin on the floor, seat centre above it
  pose: {xyz: [1.45, 0.0, 0.0], rpy_deg: [0, 0, 0]}   # back towards +x, away from the robot
  parts:
    - {name: seat, shape: box, size_m: [0.44, 0.44, 0.04], pose: {xyz: [0, 0, 0.43]}}
    - {name: leg_fl, shape: box, size_m: [0.04, 0.04, 0.41], pose: {xyz: [-0.19, 0.19, 0.205]}}
    - {name: leg_fr, shape: box, size_m: [0.04, 0.04, 0.41], pose: {xyz: [-0.19, -0.19, 0.205]}}
    - {name: leg_bl, shape: box, size_m: [0.04, 0.04, 0.41], pose: {xyz: [0.19, 0.19, 0.205]}}
    - {name: leg_br, shape: box, size_m: [0.04, 0.04, 0.41], pose: {xyz: [0.19, -0.19, 0.205]}}
    - {name: stretcher, shape: box, size_m: [0.34, 0.02, 0.03], pose: {xyz: [0.0, 0.19, 0.15]}}
    - {name: post_l, shape: box, size_m: [0.04, 0.04, 0.45], pose: {xyz: [0.19, 0.19, 0.675]}}
    - {name: post_r, shape: box, size_m: [0.04, 0.04, 0.45], pose: {xyz: [0.19, -0.19, 0.675]}}
    - {name: backrest, shape: box, size_m: [0.03, 0.34, 0.22], pose: {xyz: [0.19, 0.0, 0.74]}}

supports:
  - name: floor
    shape: box
    size_m: [2.56, 2.56, 0.02]
    pose: {xyz: [0.83, 0.0, -0.011]}   # under the workspace; top 1 mm below the robot base: the base stands free of contact

obstacles:
  - name: cabinet               # 5 cm beside the chair on its left: occludes it and keeps the arm out of that side
    shape: box
    size_m: [0.40, 0.30, 0.90]
    pose: {xyz: [1.45, 0.42, 0.45]}
  - name: column                # between robot and chair's right front: blocks sweeping motions
    shape: cylinder
    radius_m: 0.07
    height_m: 1.80
    pose: {xyz: [0.55, -0.50, 0.90]}
  - name: crate                 # behind the chair on the floor
    shape: box
    size_m: [0.30, 0.40, 0.30]
    pose: {xyz: [1.85, -0.50, 0.15], rpy_deg: [0, 0, 20]}

robot:
  builtin: large_6r
  base_pose: {xyz: [0.0, 0.0, 0.0]}
  initial_joints_deg: [-4.2, -4.6, 127.2, -8.1, -68.2, -81.6]   # 0.85 m from the ROI centre, 55 deg above it, from the robot side
  # As in the paper, the scanner looks at right angles to the last joint: 6 cm beyond the flange on
  # axis 6 (the large_6r flange frame's z axis), viewing along the flange's y axis, so the wrist can
  # pass under the seat and look up.
  sensor_mount: {xyz: [0, 0, 0.06], rpy_deg: [-90, 0, 0]}

sensor:
  width: 256
  height: 256
  fov_deg: 45
  min_range_m: 0.06
  max_range_m: 3.0
  # A varnished chair: the URG-04LX returns faulty ranges at high incidence on shiny surfaces
  # (Kneip et al., ICRA 2009), so no echo beyond 60 degrees (the bunny's matte plaster: 75).
  # It is what makes the paper's Figure 4 scan necessary: at 75 degrees, views in front of and
  # beside the seat saw 83-99 % of its underside at grazing incidence, and 9 of 11 runs never went under.
  breakdown_angle_deg: 60
  noise: {enabled: true, seed: 1}
