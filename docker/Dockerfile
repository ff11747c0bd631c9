# docker/Dockerfile: images for the robot cell, one non-root runtime target per service.
#
#   docker build -f docker/Dockerfile --target supervisor -t robot-cell/supervisor .
#   (or: docker-compose -f deploy/docker-compose.yml build, which builds every target)
#
# Stages:
#   build         Debian bookworm + every build dependency (tools/bootstrap) + the Release build
#   runtime-base  Debian bookworm + the runtime shared libraries only + user `cell` (uid 10001)
#                 + cellctl (the health-check client)
#   supervisor, perception, grasp, motion, calibration, gateway, robot-sim
#                 one per service: its binary, its config/<id>.yaml, HEALTHCHECK, EXPOSE,
#                 ENTRYPOINT
#
# Nothing is downloaded from anywhere but Debian's archive (and, through tools/bootstrap, the npm
# registry). The build context is the repo root; a host build/ tree in the context is ignored
# (removed before configuring), so a stale CMakeCache.txt cannot leak into the image.
#
# Inside a container every service listens on 0.0.0.0 (the ENTRYPOINT says so explicitly): the
# isolation is the compose file's internal robot network, not loopback.

ARG DEBIAN_IMAGE=debian:bookworm

# --------------------------------------------------------------------------------------------
FROM ${DEBIAN_IMAGE} AS build

ENV DEBIAN_FRONTEND=noninteractive
# tools/bootstrap alone first, so the (slow) dependency layer is reused while only sources
# change. It reads nothing else from the repo for its Debian packages; its npm projects are only
# needed by the tests, and are absent here, so it installs Debian packages only. (If bootstrap
# ever reads another file of the repo, copy that file here too.)
COPY tools/bootstrap /src/tools/bootstrap
RUN /src/tools/bootstrap \
 && rm -rf /var/lib/apt/lists/*

COPY . /src
WORKDIR /src
RUN rm -rf build run \
 && cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release \
 && cmake --build build \
 && test -x build/bin/cellctl

# Data the services load at run time (robot URDF, workstation cell.yaml, part library, ...) is
# staged under /stage/share with the same relative paths as in the repo; the runtime images use
# it as their working directory, so repo-relative paths in config/<id>.yaml resolve there.
# Folders that do not exist (yet) are skipped.
ARG CELL_DATA_DIRS="sim/assets sim/config"
RUN mkdir -p /stage/share \
 && for d in ${CELL_DATA_DIRS}; do \
      if [ -d "$d" ]; then mkdir -p "/stage/share/$(dirname "$d")" && cp -a "$d" "/stage/share/$d"; fi; \
    done

# --------------------------------------------------------------------------------------------
FROM ${DEBIAN_IMAGE} AS runtime-base

ENV DEBIAN_FRONTEND=noninteractive
# Runtime shared libraries only (no -dev packages, no compilers), Debian 12 package names. The
# base carries the union of what all seven services link, so the service images share its
# layers. Keep it in step with the -dev packages in tools/bootstrap: every service target runs
# `ldd` on its binary below and fails the image build, naming the library, when one is missing.
#   RPC, config, logging, metrics: gRPC 1.51, protobuf 3.21, abseil, yaml-cpp, spdlog, fmt,
#     prometheus-cpp, curl, OpenSSL, SQLite
#   perception, planning, physics, rendering, calibration, messaging: PCL 1.13, OpenCV 4.6,
#     OMPL, FCL, OctoMap, Assimp, Bullet, Embree, Ceres, urdfdom, KDL, AprilTag, Paho MQTT
ARG RUNTIME_PACKAGES="\
 libgrpc++1.51 libgrpc29 libprotobuf32 libabsl20220623 \
 libyaml-cpp0.7 libspdlog1.10 libfmt9 libprometheus-cpp-core1.0 libprometheus-cpp-pull1.0 \
 libcurl4 libssl3 libsqlite3-0 \
 libpcl-common1.13 libpcl-io1.13 libpcl-features1.13 libpcl-filters1.13 libpcl-kdtree1.13 \
 libpcl-keypoints1.13 libpcl-octree1.13 libpcl-recognition1.13 libpcl-registration1.13 \
 libpcl-sample-consensus1.13 libpcl-search1.13 libpcl-segmentation1.13 libpcl-surface1.13 \
 libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 libopencv-calib3d406 \
 libopencv-features2d406 libopencv-flann406 libopencv-contrib406 libopencv-dnn406 \
 libompl16 libfcl0.7 libccd2 liboctomap1.9 libassimp5 libtinyxml2-9 \
 libboost-serialization1.74.0 libboost-filesystem1.74.0 \
 libbullet3.24 libbullet-extras3.24 libembree3-3 libceres3 \
 liburdfdom-model3.0 liburdfdom-world3.0 liburdfdom-sensor3.0 liborocos-kdl1.5 libkdl-parser1d \
 libapriltag3 libpaho-mqtt1.3 libpaho-mqttpp3-1"
RUN apt-get update -q \
 && apt-get install -y -q --no-install-recommends ${RUNTIME_PACKAGES} \
 && rm -rf /var/lib/apt/lists/*

# The non-root user every service runs as. /var/lib/cell/{calibration,recordings} are the mount
# points of the calibration store and flight recorder volumes; created here owned by `cell`, a
# fresh named volume takes over that ownership.
RUN groupadd --system --gid 10001 cell \
 && useradd --system --uid 10001 --gid 10001 --home-dir /var/lib/cell --no-create-home \
      --shell /usr/sbin/nologin cell \
 && install -d -o 10001 -g 10001 -m 0750 /var/lib/cell /var/lib/cell/calibration \
      /var/lib/cell/recordings \
 && install -d -m 0755 /etc/cell /usr/share/cell

# cellctl: the health-check client (`cellctl health 127.0.0.1:PORT` exits 0 when SERVING).
COPY --from=build /src/build/bin/cellctl /usr/local/bin/cellctl
COPY --from=build /stage/share/ /usr/share/cell/
WORKDIR /usr/share/cell
# SIGTERM: health NOT_SERVING, graceful shutdown within --shutdown-deadline-s, exit 0.
STOPSIGNAL SIGTERM

# --------------------------------------------------------------------------------------------
# One target per service. Ports as in architecture.md §2 (gRPC / metrics).
# The `ldd` line fails the build with the missing library's name if RUNTIME_PACKAGES lacks one.

FROM runtime-base AS robot-sim
COPY --from=build /src/build/bin/cell-robot-sim /usr/local/bin/cell-robot-sim
# Its config names the assets relative to itself (../sim/assets), so it sits beside them.
COPY config/robot-sim.yaml /usr/share/cell/config/robot-sim.yaml
RUN if ldd /usr/local/bin/cell-robot-sim /usr/local/bin/cellctl | grep 'not found'; then \
      echo 'runtime-base lacks the libraries above: add their Debian packages to RUNTIME_PACKAGES' >&2; exit 1; fi
USER 10001:10001
EXPOSE 50060 9107
HEALTHCHECK --interval=10s --timeout=5s --start-period=60s --retries=3 \
  CMD ["cellctl", "health", "127.0.0.1:50060", "--timeout-ms", "3000"]
ENTRYPOINT ["cell-robot-sim", "--config", "/usr/share/cell/config/robot-sim.yaml", "--grpc-address", "0.0.0.0:50060", "--metrics-address", "0.0.0.0:9107"]

FROM runtime-base AS calibration
COPY --from=build /src/build/bin/cell-calibration /usr/local/bin/cell-calibration
COPY config/calibration.yaml /etc/cell/calibration.yaml
RUN if ldd /usr/local/bin/cell-calibration /usr/local/bin/cellctl | grep 'not found'; then \
      echo 'runtime-base lacks the libraries above: add their Debian packages to RUNTIME_PACKAGES' >&2; exit 1; fi
USER 10001:10001
# The calibration store lives in /var/lib/cell/calibration (a volume in deploy/docker-compose.yml).
VOLUME ["/var/lib/cell/calibration"]
EXPOSE 50055 9105
HEALTHCHECK --interval=10s --timeout=5s --start-period=60s --retries=3 \
  CMD ["cellctl", "health", "127.0.0.1:50055", "--timeout-ms", "3000"]
ENTRYPOINT ["cell-calibration", "--config", "/etc/cell/calibration.yaml", "--grpc-address", "0.0.0.0:50055", "--metrics-address", "0.0.0.0:9105"]

FROM runtime-base AS motion
COPY --from=build /src/build/bin/cell-motion /usr/local/bin/cell-motion
# Its config names the robot, cell and parts relative to itself (../sim/assets), so it sits
# beside them.
COPY config/motion.yaml /usr/share/cell/config/motion.yaml
RUN if ldd /usr/local/bin/cell-motion /usr/local/bin/cellctl | grep 'not found'; then \
      echo 'runtime-base lacks the libraries above: add their Debian packages to RUNTIME_PACKAGES' >&2; exit 1; fi
USER 10001:10001
EXPOSE 50054 9104
HEALTHCHECK --interval=10s --timeout=5s --start-period=60s --retries=3 \
  CMD ["cellctl", "health", "127.0.0.1:50054", "--timeout-ms", "3000"]
ENTRYPOINT ["cell-motion", "--config", "/usr/share/cell/config/motion.yaml", "--grpc-address", "0.0.0.0:50054", "--metrics-address", "0.0.0.0:9104"]

FROM runtime-base AS perception
COPY --from=build /src/build/bin/cell-perception /usr/local/bin/cell-perception
# Its config names the part library and the cell relative to itself (../sim/assets), so it sits
# beside them.
COPY config/perception.yaml /usr/share/cell/config/perception.yaml
RUN if ldd /usr/local/bin/cell-perception /usr/local/bin/cellctl | grep 'not found'; then \
      echo 'runtime-base lacks the libraries above: add their Debian packages to RUNTIME_PACKAGES' >&2; exit 1; fi
USER 10001:10001
EXPOSE 50052 9102
HEALTHCHECK --interval=10s --timeout=5s --start-period=60s --retries=3 \
  CMD ["cellctl", "health", "127.0.0.1:50052", "--timeout-ms", "3000"]
ENTRYPOINT ["cell-perception", "--config", "/usr/share/cell/config/perception.yaml", "--grpc-address", "0.0.0.0:50052", "--metrics-address", "0.0.0.0:9102"]

FROM runtime-base AS grasp
COPY --from=build /src/build/bin/cell-grasp /usr/local/bin/cell-grasp
# Its config names the part library, the cell and the robot relative to itself (../sim/assets),
# so it sits beside them. The sampled-grasp cache goes to /tmp/cell-grasp-cache.
COPY config/grasp.yaml /usr/share/cell/config/grasp.yaml
RUN if ldd /usr/local/bin/cell-grasp /usr/local/bin/cellctl | grep 'not found'; then \
      echo 'runtime-base lacks the libraries above: add their Debian packages to RUNTIME_PACKAGES' >&2; exit 1; fi
USER 10001:10001
EXPOSE 50053 9103
HEALTHCHECK --interval=10s --timeout=5s --start-period=60s --retries=3 \
  CMD ["cellctl", "health", "127.0.0.1:50053", "--timeout-ms", "3000"]
ENTRYPOINT ["cell-grasp", "--config", "/usr/share/cell/config/grasp.yaml", "--grpc-address", "0.0.0.0:50053", "--metrics-address", "0.0.0.0:9103"]

FROM runtime-base AS supervisor
COPY --from=build /src/build/bin/cell-supervisor /usr/local/bin/cell-supervisor
COPY config/supervisor.yaml /etc/cell/supervisor.yaml
RUN if ldd /usr/local/bin/cell-supervisor /usr/local/bin/cellctl | grep 'not found'; then \
      echo 'runtime-base lacks the libraries above: add their Debian packages to RUNTIME_PACKAGES' >&2; exit 1; fi
USER 10001:10001
# The flight recorder writes under /var/lib/cell/recordings (a volume in deploy/docker-compose.yml).
VOLUME ["/var/lib/cell/recordings"]
EXPOSE 50051 9101
HEALTHCHECK --interval=10s --timeout=5s --start-period=60s --retries=3 \
  CMD ["cellctl", "health", "127.0.0.1:50051", "--timeout-ms", "3000"]
ENTRYPOINT ["cell-supervisor", "--config", "/etc/cell/supervisor.yaml", "--grpc-address", "0.0.0.0:50051", "--metrics-address", "0.0.0.0:9101"]

FROM runtime-base AS gateway
# Node.js (Debian's nodejs) for the gateway's OPC UA server (MES side, port 4840), which a later
# issue adds as an npm project; its node_modules will be installed in the build stage by
# tools/bootstrap (npm ci) and copied into this target next to the binary.
RUN apt-get update -q \
 && apt-get install -y -q --no-install-recommends nodejs \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/bin/cell-gateway /usr/local/bin/cell-gateway
COPY config/gateway.yaml /etc/cell/gateway.yaml
RUN if ldd /usr/local/bin/cell-gateway /usr/local/bin/cellctl | grep 'not found'; then \
      echo 'runtime-base lacks the libraries above: add their Debian packages to RUNTIME_PACKAGES' >&2; exit 1; fi
USER 10001:10001
EXPOSE 50056 9106 4840
HEALTHCHECK --interval=10s --timeout=5s --start-period=60s --retries=3 \
  CMD ["cellctl", "health", "127.0.0.1:50056", "--timeout-ms", "3000"]
ENTRYPOINT ["cell-gateway", "--config", "/etc/cell/gateway.yaml", "--grpc-address", "0.0.0.0:50056", "--metrics-address", "0.0.0.0:9106"]
