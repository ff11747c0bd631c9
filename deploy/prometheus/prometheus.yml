# deploy/prometheus/prometheus.yml: Prometheus for one cell (deploy/docker-compose.yml).
#
# Targets are the compose service names on the robot network, each on its metrics port
# (architecture.md §2). One job per service, named by the service id, so `up{job="motion"}` and
# `sum by (job) (rate(grpc_server_handled_total[5m]))` read naturally in rules and dashboards.
# Checked by `promtool check config` (tests/integration/compose_test.sh).

global:
  scrape_interval: 5s
  scrape_timeout: 4s
  evaluation_interval: 5s
  # For federation across the cells of a line (deploy/k8s), each cell's Prometheus adds a
  # `cell` external label; a single compose cell needs none.

# Recording and alert rules (issue 10). Relative to this file: /etc/prometheus/rules in the
# container. An empty folder is fine.
rule_files:
  - rules/*.yml

scrape_configs:
  - job_name: supervisor
    static_configs:
      - targets: ["supervisor:9101"]
  - job_name: perception
    static_configs:
      - targets: ["perception:9102"]
  - job_name: grasp
    static_configs:
      - targets: ["grasp:9103"]
  - job_name: motion
    static_configs:
      - targets: ["motion:9104"]
  - job_name: calibration
    static_configs:
      - targets: ["calibration:9105"]
  - job_name: gateway
    static_configs:
      - targets: ["gateway:9106"]
  - job_name: robot-sim
    static_configs:
      - targets: ["robot-sim:9107"]
  - job_name: prometheus
    static_configs:
      - targets: ["127.0.0.1:9090"]
