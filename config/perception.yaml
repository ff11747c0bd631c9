# cell-perception configuration. Every key can be overridden by a CELL_<KEY> environment variable
# or a --<key> flag (see `cell-perception --help`); an unknown key stops the service (exit code 2).
grpc_address: 127.0.0.1:50052
metrics_address: 127.0.0.1:9102
log_level: info
log_format: text
shutdown_deadline_s: 5
