# cell-motion configuration. Every key can be overridden by a CELL_<KEY> environment variable
# or a --<key> flag (see `cell-motion --help`); an unknown key stops the service (exit code 2).
grpc_address: 127.0.0.1:50054
metrics_address: 127.0.0.1:9104
log_level: info
log_format: text
shutdown_deadline_s: 5
