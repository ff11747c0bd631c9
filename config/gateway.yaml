# cell-gateway configuration. Every key can be overridden by a CELL_<KEY> environment variable
# or a --<key> flag (see `cell-gateway --help`); an unknown key stops the service (exit code 2).
grpc_address: 127.0.0.1:50056
metrics_address: 127.0.0.1:9106
log_level: info
log_format: text
shutdown_deadline_s: 5
supervisor_address: 127.0.0.1:50051
mqtt_url: tcp://127.0.0.1:1883
