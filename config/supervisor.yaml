# cell-supervisor configuration. Every key can be overridden by a CELL_<KEY> environment variable
# or a --<key> flag (see `cell-supervisor --help`); an unknown key stops the service (exit code 2).
grpc_address: 127.0.0.1:50051
metrics_address: 127.0.0.1:9101
log_level: info
log_format: text
shutdown_deadline_s: 5
robot_address: 127.0.0.1:50060
perception_address: 127.0.0.1:50052
grasp_address: 127.0.0.1:50053
motion_address: 127.0.0.1:50054
calibration_address: 127.0.0.1:50055

# The cell (relative paths resolve against this file's folder).
cell_id: cell-01
cell: ../sim/assets/cell/cell.yaml
parts_dir: ../sim/assets/parts
urdf: ../sim/assets/robot/humanoid.urdf
limits: ../sim/assets/robot/limits.yaml
part_type: bracket
bin_parts: 20                    # parts a full bin is believed to hold
initial_mode: produce            # produce | maintenance | manual

# The cycle and its recovery.
plan_attempts: 3                 # grasp options PlanPick tries per look
max_failed_picks: 3              # consecutive, then the arm to its safe pose, HELD and an alarm
max_shakes: 6                    # bin shakes per pick when nothing is pickable or graspable
avoid_radius_m: 0.01             # a failed grasp's neighbourhood is not tried again in the cycle
step_retries: 1                  # a failed robot step is retried once before the cell holds
speed_scaling: 1.0
insertion: auto                  # compliant | stiff | auto (compliant, stiff when refused)
plan_seed: 0                     # 0 = the motion service's seed
heartbeat: true                  # feed the robot's 500 ms heartbeat watchdog
heartbeat_period_ms: 100
