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
