# deploy/docker-compose.yml: the whole robot cell on one industrial PC.
#
#   docker-compose -f deploy/docker-compose.yml build     # images from docker/Dockerfile
#   docker-compose -f deploy/docker-compose.yml up -d
#   docker-compose -f deploy/docker-compose.yml ps        # health of every container
#
# Written for Debian 12's docker-compose 1.29.2 (file format 3.8; 1.29 validates every 3.x file
# against the Compose Specification, which accepts `depends_on: {X: {condition:
# service_healthy}}`). Checked by tests/integration/compose_test.sh.
#
# Networks (the field report's VLAN lesson, architecture.md §8):
#   robot  internal: no route off the host, no published ports. Every cell service is on it.
#   plant  the control room / MES side: only the gateway, the broker and the dashboards
#          (prometheus, later grafana and alertmanager).
# The gateway is the only cell service on both. Prometheus is on both because it scrapes every
# service's metrics port on the robot network.
#
# Before the first `up`: create the broker's password file (not committed), see
# deploy/mosquitto/mosquitto.conf.

version: "3.8"

# Common to the seven cell services. Each service's healthcheck runs cellctl (in the image)
# against its own gRPC port; exit 0 = SERVING.
x-cell-service: &cell-service
  restart: unless-stopped
  networks:
    - robot
  # SIGTERM -> NOT_SERVING -> graceful shutdown; SIGKILL only after this.
  stop_grace_period: 20s
  cap_drop:
    - ALL
  security_opt:
    - no-new-privileges:true
  logging:
    driver: json-file
    options:
      max-size: "20m"
      max-file: "5"

x-cell-healthcheck-timing: &cell-healthcheck-timing
  interval: 10s
  timeout: 5s
  retries: 3
  start_period: 60s

services:
  robot-sim:
    <<: *cell-service
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: robot-sim
    image: robot-cell/robot-sim:${CELL_IMAGE_TAG:-latest}
    healthcheck:
      <<: *cell-healthcheck-timing
      test: ["CMD", "cellctl", "health", "127.0.0.1:50060", "--timeout-ms", "3000"]

  calibration:
    <<: *cell-service
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: calibration
    image: robot-cell/calibration:${CELL_IMAGE_TAG:-latest}
    volumes:
      - calibration-store:/var/lib/cell/calibration
    healthcheck:
      <<: *cell-healthcheck-timing
      test: ["CMD", "cellctl", "health", "127.0.0.1:50055", "--timeout-ms", "3000"]

  motion:
    <<: *cell-service
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: motion
    image: robot-cell/motion:${CELL_IMAGE_TAG:-latest}
    healthcheck:
      <<: *cell-healthcheck-timing
      test: ["CMD", "cellctl", "health", "127.0.0.1:50054", "--timeout-ms", "3000"]

  perception:
    <<: *cell-service
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: perception
    image: robot-cell/perception:${CELL_IMAGE_TAG:-latest}
    healthcheck:
      <<: *cell-healthcheck-timing
      test: ["CMD", "cellctl", "health", "127.0.0.1:50052", "--timeout-ms", "3000"]

  grasp:
    <<: *cell-service
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: grasp
    image: robot-cell/grasp:${CELL_IMAGE_TAG:-latest}
    # Appended to the image's ENTRYPOINT (--config, --grpc-address, --metrics-address).
    command: ["--motion-address", "motion:50054"]
    depends_on:
      motion:
        condition: service_healthy
    healthcheck:
      <<: *cell-healthcheck-timing
      test: ["CMD", "cellctl", "health", "127.0.0.1:50053", "--timeout-ms", "3000"]

  supervisor:
    <<: *cell-service
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: supervisor
    image: robot-cell/supervisor:${CELL_IMAGE_TAG:-latest}
    command:
      - --robot-address
      - robot-sim:50060
      - --perception-address
      - perception:50052
      - --grasp-address
      - grasp:50053
      - --motion-address
      - motion:50054
      - --calibration-address
      - calibration:50055
    depends_on:
      robot-sim:
        condition: service_healthy
      calibration:
        condition: service_healthy
      motion:
        condition: service_healthy
      perception:
        condition: service_healthy
      grasp:
        condition: service_healthy
    volumes:
      - flight-recorder:/var/lib/cell/recordings
    # No `ports:`. The supervisor's gRPC 50051 (integrators, grpcurl) is deliberately NOT
    # published: the robot network is isolated (internal), and nothing on the plant side may
    # reach the cell's control API directly. The MES and the control room go through the
    # gateway; integrators work on the robot side (`docker-compose exec supervisor cellctl ...`,
    # or a debugging container attached to the robot network).
    healthcheck:
      <<: *cell-healthcheck-timing
      test: ["CMD", "cellctl", "health", "127.0.0.1:50051", "--timeout-ms", "3000"]

  gateway:
    <<: *cell-service
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: gateway
    image: robot-cell/gateway:${CELL_IMAGE_TAG:-latest}
    command:
      - --supervisor-address
      - supervisor:50051
      - --mqtt-url
      - tcp://mosquitto:1883
    depends_on:
      supervisor:
        condition: service_healthy
      # The broker has no healthcheck (it needs credentials to be probed); the gateway retries
      # the broker on its own (the broker going down is one of the cell's fault cases).
      mosquitto:
        condition: service_started
    # The only cell service on the plant network.
    networks:
      - robot
      - plant
    ports:
      - "${CELL_PLANT_BIND_ADDRESS:-0.0.0.0}:4840:4840"    # OPC UA for the MES
      - "${CELL_PLANT_BIND_ADDRESS:-0.0.0.0}:50056:50056"  # gateway gRPC
    healthcheck:
      <<: *cell-healthcheck-timing
      test: ["CMD", "cellctl", "health", "127.0.0.1:50056", "--timeout-ms", "3000"]

  # MQTT broker: the control room's side of the cell (alarms, state, cycles).
  mosquitto:
    image: eclipse-mosquitto:2
    restart: unless-stopped
    networks:
      - plant
    ports:
      - "${CELL_PLANT_BIND_ADDRESS:-0.0.0.0}:1883:1883"
    volumes:
      # mosquitto.conf, acl and the (uncommitted) passwd file.
      - ./mosquitto:/mosquitto/config:ro
      - mosquitto-data:/mosquitto/data
    logging:
      driver: json-file
      options:
        max-size: "20m"
        max-file: "5"

  prometheus:
    image: prom/prometheus:v2.42.0
    restart: unless-stopped
    # robot: to scrape the services' metrics ports; plant: to serve the dashboards.
    networks:
      - robot
      - plant
    ports:
      - "${CELL_PLANT_BIND_ADDRESS:-0.0.0.0}:9090:9090"
    volumes:
      - ./prometheus/prometheus.yml:/etc/prometheus/prometheus.yml:ro
      - ./prometheus/rules:/etc/prometheus/rules:ro
      - prometheus-data:/prometheus
    command:
      - --config.file=/etc/prometheus/prometheus.yml
      - --storage.tsdb.path=/prometheus
      - --storage.tsdb.retention.time=30d
    healthcheck:
      test: ["CMD", "wget", "-q", "-O", "/dev/null", "http://127.0.0.1:9090/-/healthy"]
      interval: 15s
      timeout: 5s
      retries: 3
    logging:
      driver: json-file
      options:
        max-size: "20m"
        max-file: "5"

  # Later (issue 10): grafana (plant + robot like prometheus), alertmanager (plant).

networks:
  robot:
    internal: true
  plant: {}

volumes:
  calibration-store: {}
  flight-recorder: {}
  mosquitto-data: {}
  prometheus-data: {}
