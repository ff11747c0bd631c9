# cell-motion configuration. Every key can be overridden by a CELL_<KEY> environment variable
# or a --<key> flag (see `cell-motion --help`); an unknown key stops the service (exit code 2).
grpc_address: 127.0.0.1:50054
metrics_address: 127.0.0.1:9104
log_level: info
log_format: text
shutdown_deadline_s: 5

# Models (relative paths resolve against this file's folder).
urdf: ../sim/assets/robot/humanoid.urdf
limits: ../sim/assets/robot/limits.yaml
srdf: ""                         # none: groups from the limits file, adjacent links disabled
cell: ../sim/assets/cell/cell.yaml
parts_dir: ../sim/assets/parts

# Planning defaults (a request's 0 means these).
default_timeout_s: 2             # budget without timeout_s and without a call deadline, s
default_padding: 0.0             # search padding of obstacles, m (validation never pads)
occupancy_resolution: 0.005      # octree leaf of occupancy clouds, m
seed: 1                          # sampling seed: plans are reproducible
planner: rrt_connect             # rrt_connect | rrt_star | prm | bit_star
sample_dt: 0.008                 # time between trajectory points, s
ik_restarts: 16                  # random IK restarts per target
path_restarts: 3                 # extra searches for paths with corners (cycle time over ~50 ms)
carry_velocity_scaling: 0.6      # PlanPick's lift and transfer (a part held by friction)
carry_acceleration_scaling: 0.25 #   the hand peaks near 2.5 m/s² (7 at full limits; slip check: 2)
start_bounds_tolerance: 0.05     # a measured start this far past a joint limit counts as on it
cartesian:
  max_step: 0.002                # TCP translation between interpolated poses, m
  max_rotation_step: 0.02        # TCP rotation between interpolated poses, rad
  min_manipulability: 0.001      # below: SINGULAR, m^3
  max_joint_step: 0.05           # IK continuity, rad
