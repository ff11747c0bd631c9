#!/usr/bin/env bash
# cellctl's supervisor commands against the real cell-supervisor (with cell-robot-sim and
# cell-motion behind it, which RESET needs to move the arm to its safe pose), on free ports:
# a refused command exits 1 with the supervisor's reason and changes nothing, bad options
# exit 2, an unreachable supervisor exits 3 naming it; reset, mode, cell, watch and ack work.
set -uo pipefail
root=${1:-$(cd "$(dirname "$0")/../.." && pwd)}
bin=${2:-$root/build/bin}
tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  wait 2>/dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT
fail=0
for exe in cell-robot-sim cell-motion cell-supervisor cellctl; do
  [ -x "$bin/$exe" ] || { echo "FAIL: $bin/$exe missing"; exit 1; }
done
port() {  # ready file -> gRPC port, waiting up to 60 s
  for _ in $(seq 600); do
    if [ -s "$1" ]; then grep -o '"grpc_port": *[0-9]*' "$1" | grep -o '[0-9]*$'; return 0; fi
    sleep 0.1
  done
  return 1
}
start() {  # id binary config [args...]
  local id=$1 exe=$2 config=$3
  shift 3
  "$bin/$exe" --config "$root/config/$config" --grpc-address 127.0.0.1:0 \
    --metrics-address 127.0.0.1:0 --ready-file "$tmp/$id.json" "$@" >"$tmp/$id.log" 2>&1 &
  pids+=($!)
}
start sim cell-robot-sim robot-sim.yaml
start motion cell-motion motion.yaml
sim_port=$(port "$tmp/sim.json") || { echo "FAIL: robot-sim not ready"; cat "$tmp/sim.log"; exit 1; }
motion_port=$(port "$tmp/motion.json") || { echo "FAIL: motion not ready"; cat "$tmp/motion.log"; exit 1; }
start sup cell-supervisor supervisor.yaml --robot-address "127.0.0.1:$sim_port" \
  --motion-address "127.0.0.1:$motion_port" --perception-address 127.0.0.1:1 \
  --grasp-address 127.0.0.1:1
sup_port=$(port "$tmp/sup.json") || { echo "FAIL: supervisor not ready"; cat "$tmp/sup.log"; exit 1; }
ctl() { timeout 120 "$bin/cellctl" "$@" --supervisor "127.0.0.1:$sup_port"; }

check() {  # name expected_rc pattern command...
  local name=$1 want=$2 pattern=$3
  shift 3
  local out rc
  out=$("$@" 2>&1); rc=$?
  if [ "$rc" -ne "$want" ] || ! grep -qE -- "$pattern" <<<"$out"; then
    echo "FAIL $name: exit $rc (want $want), output: $out"; fail=1
  else
    echo "ok - $name: exit $rc: $(head -1 <<<"$out")"
  fi
}

check "START from STOPPED is refused with the allowed commands" 1 \
  "FAILED_PRECONDITION: command START is not allowed in state STOPPED.*allowed: RESET" ctl start
check "the refusal changed nothing" 0 "STOPPED \(PRODUCE\)" ctl cell
check "an unknown mode is a bad option" 2 "not produce, maintenance or manual" ctl mode bogus
check "CLEAR from STOPPED is refused" 1 "not allowed in state STOPPED" ctl clear --user alice
check "mode manual in STOPPED" 0 "PRODUCE -> MANUAL" ctl mode manual
check "mode back to produce" 0 "MANUAL -> PRODUCE" ctl mode produce
check "RESET by a named person" 0 "STOPPED -> RESETTING" ctl reset --user alice
for _ in $(seq 300); do
  ctl cell 2>/dev/null | grep -q "IDLE" && break
  sleep 0.2
done
check "RESET reaches IDLE (arm at its safe pose)" 0 "IDLE \(PRODUCE\)" ctl cell
check "cell --json" 0 '"state": "PACKML_STATE_IDLE"' ctl cell --json
# The status line carries the robot's clock (sim time since the start), not 0.
check "watch prints the status first" 0 " ([1-9][0-9]*\.[0-9]{2}|0\.([0-9][1-9]|[1-9][0-9])) status IDLE PRODUCE" \
  ctl watch --max-events 1
check "watch refuses an unknown kind" 2 "--kinds 'bogus'" ctl watch --kinds bogus
check "ack of an unknown alarm" 1 "NOT_FOUND.*a-999999" ctl ack a-999999
check "an unreachable supervisor" 3 "127.0.0.1:1 unreachable" \
  timeout 60 "$bin/cellctl" cell --supervisor 127.0.0.1:1 --timeout-ms 2000
check "a malformed address" 2 "is not host:port" "$bin/cellctl" cell --supervisor nowhere
exit $fail
