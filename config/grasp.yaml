# cell-grasp configuration. Every key can be overridden by a CELL_<KEY> environment variable
# or a --<key> flag (see `cell-grasp --help`); an unknown key stops the service (exit code 2).
grpc_address: 127.0.0.1:50053
metrics_address: 127.0.0.1:9103
log_level: info
log_format: text
shutdown_deadline_s: 5

# Models (relative paths resolve against this file's folder).
parts_dir: ../sim/assets/parts        # grasp annotations, meshes, masses, fixture seats
cell: ../sim/assets/cell/cell.yaml    # fixture, conveyor, stations
urdf: ../sim/assets/robot/humanoid.urdf   # the robot's own gripper is read from it
limits: ../sim/assets/robot/limits.yaml
carry_pose: bin_view                  # where the part goes after the lift: the slip check
                                      # follows the hand there
gripper_name: parallel_90             # its gripper_id in requests
gripper_flange_link: arm_link_7
gripper_tcp_link: tcp
gripper_finger_joint: finger_left     # prismatic, jaw gap = 2 q
gripper_housing_links: palm,camera_link
gripper_friction: 0.0                 # pad friction; 0 = the part material's
grippers_file: ""                     # more grippers (YAML, see services/grasp/grpc/gripper_file.h)
model_cache_dir: ""                   # empty = $XDG_CACHE_HOME/cell-grasp or /tmp/cell-grasp-cache
model_cache: true                     # grasps sampled on the CAD, keyed by mesh + gripper + options

# Reachability through the motion service (batched ComputeIk).
motion_address: 127.0.0.1:50054
motion_timeout_s: 5                   # all ComputeIk calls of a request without a deadline, s
ik_group: arm
ik_tip_link: tcp
ik_max_solutions: 4                   # per pose; one IK branch per candidate is chosen among them
ik_restarts: 0                        # 0 = the motion service's ik_restarts
ik_max_branch_distance: 0.5           # rad from the pre-grasp solution before a re-solve
ik_max_reseed_calls: 4                # extra ComputeIk calls per batch for branch jumps
occupancy_resolution: 0.0             # octree leaf of the scene cloud, m; 0 = motion's

# Ranking: total score = sum of weight x term, the weights sum to 1 (a request's 0 means these).
weights:
  antipodality: 0.15                  # contact normals along the closing axis
  friction_margin: 0.10               # inside the friction cone
  slip_margin: 0.25                   # weight torque about the grasp axis vs. friction
  clearance: 0.15                     # fingers and palm to obstacles
  reachability: 0.15                  # manipulability at the IK solutions
  pickability: 0.20                   # perception's pickability
max_grasps: 4
min_score: 0.2
approach_distance: 0.08               # pre-grasp to grasp, m
lift_height: 0.12                     # lift above the grasp, m
open_margin: 0.012                    # opening beyond the grasp width for the approach, m
grip_force: 120                       # N per jaw, capped by the gripper (a 2.3 kg part held
                                      # off its centre needs the torsional friction)
close_speed: 0.05                     # m/s
slip_safety_factor: 1.5               # slip torque and load below friction limits / this
max_approach_tilt: 0.8                # rad from straight down (steeper approaches into a pile
                                      # slid off thin edges and into parts the camera hid)
roll_steps: 24                        # turns of each model grasp about its closing axis
roll_min_gain: 0.15                   # rad nearer vertical for a turned grasp to be tried
max_position_stddev: 0.004            # m: a worse pose gets model-free grasps only
max_rotation_stddev: 0.05             # rad
manipulability_full: 0.05             # m^3 at which the reachability term is 1
reachability_batch: 6                 # candidates per ComputeIk batch, best first
enough_candidates: 24                 # passing candidates after which no further target is tried
min_targets: 3                        # ... once this many target parts were tried

# Candidates sampled offline on the CAD (per part type and gripper, cached).
model_sampling:
  surface_samples: 1200
  approach_angles: 8
  depths: 2
  min_antipodality: 0.9
  max_grasps: 192
  seed: 1

# Model-free candidates on the scene cloud (GPD-style fallback).
scene_sampling:
  samples: 200
  normal_radius: 0.008                # m
  min_antipodality: 0.85
  max_approach_tilt: 0.6              # rad
  approach_angles: 4
  seed: 1

# The gripper against the bin, the neighbours and the scene points.
world:
  octree_resolution: 0.005            # m; the motion service's occupancy_resolution: the same
                                      # voxels in the base frame, so a grasp clear here is clear
                                      # for the descend and lift PlanPick checks
  points_as_motion_sees_them: true    # every scene point but the target's label is an obstacle
                                      # (as in PlanPick); false: the two margins below apply
  bin_point_margin: 0.006             # m: scene points this close to the bin are the bin's
  part_point_margin: 0.004            # m: scene points this close to a part are the part's
  rim_band: 0.01                      # m: contacts this far below the rim are COLLISION_BIN_RIM
  clearance_full: 0.01                # m at which the clearance term is 1

# Placement into the fixture or onto the conveyor (a request's 0 means these).
placement:
  approach_distance: 0.06             # pre-place to place along the insertion axis, m
  retreat_distance: 0.08              # after release along the TCP's -z, m
  release_margin: 0.01                # opening beyond the grasp width for the release, m
  max_insertion_force: 40             # N
  conveyor_release_height: 0.005      # m above the belt
