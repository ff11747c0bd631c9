# cell-robot-sim configuration. Every key can be overridden by a CELL_<KEY> environment variable
# or a --<key> flag (see `cell-robot-sim --help`); an unknown key stops the service (exit code 2).
grpc_address: 127.0.0.1:50060
metrics_address: 127.0.0.1:9107
log_level: info
log_format: text
shutdown_deadline_s: 5

# Models (relative paths resolve against this file's folder).
urdf: ../sim/assets/robot/humanoid.urdf
limits: ../sim/assets/robot/limits.yaml
cell: ../sim/assets/cell/cell.yaml
parts_dir: ../sim/assets/parts
randomization: ../sim/config/randomization.yaml

# Simulation.
control_rate_hz: 500             # control and physics rate, Hz (sim time)
time_mode: real_time             # real_time | fast
fast_max_real_time_factor: 200   # fast mode: at most this many sim seconds per wall second
seed: 1                          # seed of the first episode (SimControl.Reset chooses later ones)
randomize: true                  # first episode with the randomization above (false: none)
start_station: bin
default_parts: bracket:20        # bin contents of an episode, type:count,...

# Machine and robot.
machining_time_s: 20             # CNC cycle, s (sim time)
walk_speed: 0.6                  # nominal gait, m/s
heartbeat_timeout_ms: 500        # watchdog: stop and retreat after this silence (wall time)
