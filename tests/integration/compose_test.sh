#!/usr/bin/env bash
# tests/integration/compose_test.sh: validates deploy/docker-compose.yml and
# deploy/prometheus/prometheus.yml without a Docker engine (images are not built here).
#
#   tests/integration/compose_test.sh [REPO_ROOT]      (default: this script's ../..)
#
# 1. `docker-compose -f deploy/docker-compose.yml config -q` (Debian 12's docker-compose 1.29)
# 2. On the resolved `docker-compose config` output:
#    - network `robot` is internal, network `plant` is not;
#    - the seven cell services exist, each built from docker/Dockerfile with `target: <id>`;
#    - every cell service is on the robot network only, except the gateway (robot + plant);
#    - every cell service has a restart policy (not "no") and a healthcheck that runs
#      `cellctl health 127.0.0.1:<its gRPC port>`;
#    - no cell service but the gateway publishes a port;
#    - mosquitto and prometheus exist; prometheus is on both networks (it scrapes the robot side).
# 3. deploy/prometheus/prometheus.yml scrapes every service's metrics port by service name, and
#    `promtool check config` accepts it (when promtool is installed).
# Exits non-zero with a message naming each failure.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=${1:-"$here/../.."}
root=$(cd "$root" && pwd)
compose_file=deploy/docker-compose.yml
prom_file=deploy/prometheus/prometheus.yml

fail() { echo "compose_test: FAIL: $*" >&2; exit 1; }

cd "$root"
[ -f "$compose_file" ] || fail "$root/$compose_file does not exist"
command -v docker-compose >/dev/null \
  || fail "docker-compose not found (Debian's docker-compose; tools/bootstrap installs it)"

# docker-compose reads .env and COMPOSE_* from the environment; keep the check about the file.
unset COMPOSE_FILE COMPOSE_PROJECT_NAME COMPOSE_PATH_SEPARATOR || true

if ! out=$(docker-compose -f "$compose_file" config -q 2>&1); then
  echo "$out" >&2
  fail "docker-compose config -q rejected $compose_file (output above)"
fi

resolved=$(mktemp)
trap 'rm -f "$resolved"' EXIT
docker-compose -f "$compose_file" config > "$resolved" 2>/dev/null \
  || fail "docker-compose config failed on $compose_file"

# A Python with PyYAML: Debian's docker-compose runs on /usr/bin/python3 with python3-yaml, so
# that one has it whenever docker-compose is present.
py=""
for cand in python3 /usr/bin/python3; do
  if command -v "$cand" >/dev/null && "$cand" -c 'import yaml' 2>/dev/null; then py=$cand; break; fi
done
[ -n "$py" ] || fail "no python3 with PyYAML (python3-yaml) to parse the compose output"

"$py" - "$resolved" "$prom_file" <<'PY'
import sys
import yaml

resolved_path, prom_path = sys.argv[1], sys.argv[2]
# id -> (gRPC port, metrics port), as in architecture.md §2.
CELL = {
    "supervisor": (50051, 9101),
    "perception": (50052, 9102),
    "grasp": (50053, 9103),
    "motion": (50054, 9104),
    "calibration": (50055, 9105),
    "gateway": (50056, 9106),
    "robot-sim": (50060, 9107),
}
errors = []

with open(resolved_path) as f:
    cfg = yaml.safe_load(f) or {}

networks = cfg.get("networks") or {}
for name in ("robot", "plant"):
    if name not in networks:
        errors.append(f"network '{name}' is not defined")
if "robot" in networks and (networks["robot"] or {}).get("internal") is not True:
    errors.append("network 'robot' is not marked internal: true")
if "plant" in networks and (networks["plant"] or {}).get("internal") is True:
    errors.append("network 'plant' is internal: the gateway could not reach the plant")

services = cfg.get("services") or {}

def nets_of(svc):
    n = svc.get("networks")
    if n is None:
        return {"default"}
    return set(n) if isinstance(n, (list, dict)) else {str(n)}

for sid, (grpc_port, _) in CELL.items():
    svc = services.get(sid)
    if svc is None:
        errors.append(f"service '{sid}' is missing")
        continue
    build = svc.get("build") or {}
    if not isinstance(build, dict) or build.get("target") != sid:
        errors.append(f"service '{sid}': build.target is {build.get('target') if isinstance(build, dict) else build!r}, expected '{sid}'")
    elif not str(build.get("dockerfile", "")).endswith("docker/Dockerfile"):
        errors.append(f"service '{sid}': build.dockerfile is {build.get('dockerfile')!r}, expected docker/Dockerfile")

    want = {"robot", "plant"} if sid == "gateway" else {"robot"}
    got = nets_of(svc)
    if got != want:
        errors.append(f"service '{sid}' is on networks {sorted(got)}, expected {sorted(want)}")

    restart = svc.get("restart")
    if not restart or str(restart) == "no":
        errors.append(f"service '{sid}' has no restart policy")

    hc = svc.get("healthcheck")
    if not hc or hc.get("disable"):
        errors.append(f"service '{sid}' has no healthcheck")
    else:
        test = hc.get("test")
        text = " ".join(test) if isinstance(test, list) else str(test or "")
        if "cellctl" not in text or " health " not in f" {text} ":
            errors.append(f"service '{sid}': healthcheck {text!r} does not run 'cellctl health'")
        elif f"127.0.0.1:{grpc_port}" not in text:
            errors.append(f"service '{sid}': healthcheck {text!r} does not probe 127.0.0.1:{grpc_port}")

    if sid != "gateway" and svc.get("ports"):
        errors.append(f"service '{sid}' publishes ports {svc['ports']}: only the gateway may (robot network is isolated)")

for sid in ("mosquitto", "prometheus"):
    if sid not in services:
        errors.append(f"service '{sid}' is missing")
if "prometheus" in services and not {"robot", "plant"} <= nets_of(services["prometheus"]):
    errors.append(f"service 'prometheus' is on {sorted(nets_of(services['prometheus']))}: it must be on robot (to scrape) and plant")
if "mosquitto" in services and "robot" in nets_of(services["mosquitto"]):
    errors.append("service 'mosquitto' is on the robot network: the broker belongs to the plant side")

# Prometheus scrapes every cell service's metrics port by compose service name.
try:
    with open(prom_path) as f:
        prom = yaml.safe_load(f) or {}
except OSError as e:
    errors.append(f"cannot read {prom_path}: {e}")
    prom = {}
targets = set()
for job in prom.get("scrape_configs") or []:
    for sc in job.get("static_configs") or []:
        targets.update(sc.get("targets") or [])
for sid, (_, metrics_port) in CELL.items():
    if f"{sid}:{metrics_port}" not in targets:
        errors.append(f"{prom_path} does not scrape {sid}:{metrics_port}")

if errors:
    for e in errors:
        print(f"compose_test: FAIL: {e}", file=sys.stderr)
    sys.exit(1)
print(f"compose_test: compose structure OK ({len(services)} services, robot network internal)")
PY

if command -v promtool >/dev/null; then
  if ! out=$(promtool check config "$prom_file" 2>&1); then
    echo "$out" >&2
    fail "promtool check config rejected $prom_file (output above)"
  fi
  echo "compose_test: promtool check config OK"
else
  echo "compose_test: promtool not installed, skipped 'promtool check config'"
fi
echo "compose_test: PASS"
