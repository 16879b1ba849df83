# The Stanford bunny (0.25 m) on a pedestal, scanned by the KUKA KR5 sixx R650 (reach ~0.65 m).
# A post beside the bunny and a low wall on the other side occlude parts of it and block some arm
# motions. Format: docs/scenes.md. World: z up, metres; the robot base at the origin.
name: bunny
description: Stanford bunny on a pedestal, KR5 sixx R650, a post and a wall beside it

workspace:                      # the paper's imaging workspace: a 2.56 m cube at 1 cm
  origin_m: [-1.28, -1.28, -0.04]
  size_m: 2.56
  voxel_m: 0.01

roi:                            # what planners know of the object: it lies inside this box, which
  center_m: [0.42, 0.0, 0.337]  # starts 4 mm above the pedestal (z 0.204 .. 0.47): else its top is
  half_extents_m: [0.15, 0.15, 0.133]   # modelled too (20 % of the model once) and draws views to its rim

object:
  name: bunny
  mesh: meshes/bunny.ply        # y up in the file
  up_axis: y
  target_size_m: 0.25           # largest extent after the up-axis turn
  anchor: bottom_center         # the pose places the bunny's bottom centre
  pose: {xyz: [0.42, 0.0, 0.20], rpy_deg: [0, 0, 160]}   # face turned towards the robot

supports:
  - name: floor
    shape: box
    size_m: [2.56, 2.56, 0.02]
    pose: {xyz: [0.0, 0.0, -0.011]}   # top 1 mm below the robot base: the base stands free of contact
  - name: pedestal
    shape: cylinder
    radius_m: 0.11
    height_m: 0.20
    pose: {xyz: [0.42, 0.0, 0.10]}

obstacles:
  - name: post                  # beside the bunny, taller than it: hides its left flank
    shape: box
    size_m: [0.05, 0.05, 0.75]
    pose: {xyz: [0.40, 0.24, 0.375]}
  - name: wall                  # low wall on the right, between the robot's side and the bunny
    shape: box
    size_m: [0.32, 0.03, 0.36]
    pose: {xyz: [0.38, -0.23, 0.18]}
  - name: ball                  # on the floor in front of the pedestal: blocks low views
    shape: sphere
    radius_m: 0.06
    pose: {xyz: [0.25, 0.10, 0.06]}

robot:
  urdf: ../robots/kuka_kr5_sixx_r650/kr5_sixx_r650.urdf
  base_pose: {xyz: [0.0, 0.0, 0.0]}
  initial_joints_deg: [11.9, -35.3, 48.2, 88.2, -82.1, -132.0]   # 0.30 m from the ROI centre, 55 deg above it, from the robot side
  # As in the paper, the scanner looks at right angles to the last joint (whose rotation sweeps the
  # line scanner): 6 cm beyond the flange on axis 6 (the KR5 flange frame's x axis), viewing axis
  # along the flange's y axis. This lets the wrist stay level while the sensor looks up or down,
  # which opens most views to a 6R arm.
  sensor_mount: {xyz: [0.06, 0, 0], rpy_deg: [-90, 0, 0]}

sensor:                         # Hokuyo URG-04LX swept into a 256x256 image
  width: 256
  height: 256
  fov_deg: 45
  min_range_m: 0.06
  max_range_m: 3.0
  breakdown_angle_deg: 75
  noise:
    enabled: true
    seed: 1
    near_m: 0.010               # +-10 mm up to 1 m (read as 3 sigma)
    near_limit_m: 1.0
    far_fraction: 0.01          # 1 % of the range beyond
    clip_sigma: 3.0
