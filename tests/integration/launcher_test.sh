#!/usr/bin/env bash
# Integration test of the launcher, tools/cell (issue 2, "Done when"): `up` brings the seven
# services up SERVING, a service killed with SIGKILL is SERVING again within 5 s and the restart is
# logged, and `down` leaves no process of ours behind.
#
# Runs beside a real cell: its own run directory and every port shifted by CELL_PORT_OFFSET.
#
#   tests/integration/launcher_test.sh [REPO_ROOT [BUILD_DIR]]
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "${1:-$here/../..}" && pwd)
build_dir=$(readlink -m "${2:-$root/build}")
cell=$root/tools/cell
cellctl=$build_dir/bin/cellctl
victim=perception

fail() {
  printf 'launcher_test: FAIL: %s\n' "$*" >&2
  exit 1
}
note() { printf 'launcher_test: %s\n' "$*" >&2; }

[[ -x $cell ]] || fail "$cell is missing or not executable"
[[ -x $cellctl ]] || fail "$cellctl is missing (build first)"

run_dir=$(mktemp -d "${TMPDIR:-/tmp}/cell-launcher-test.XXXXXX")
export CELL_RUN_DIR=$run_dir CELL_BUILD_DIR=$build_dir

# An offset whose 14 ports are all free (they are checked again by `up`).
ports_free() {
  command -v ss >/dev/null || return 0
  local p
  for p in 50051 50052 50053 50054 50055 50056 50060 9101 9102 9103 9104 9105 9106 9107; do
    [[ -z $(ss -Htln "sport = :$((p + $1))") ]] || return 1
  done
}
offset=$((1000 + $$ % 500 * 20))
for _ in $(seq 20); do
  ports_free "$offset" && break
  offset=$((1000 + (offset - 1000 + 20) % 10000))
done
export CELL_PORT_OFFSET=$offset
note "run directory $run_dir, port offset $offset"

finished=0
cleanup() {
  local rc=$?
  "$cell" down >/dev/null 2>&1 || note "cleanup: 'tools/cell down' failed"
  if ((!finished)); then
    note "cell.log:"
    cat "$run_dir/cell.log" >&2 2>/dev/null || true
    note "last lines of logs/$victim.log:"
    tail -n 20 "$run_dir/logs/$victim.log" >&2 2>/dev/null || true
  fi
  rm -rf "$run_dir"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

alive() {
  local stat
  stat=$(cat "/proc/$1/stat" 2>/dev/null) || return 1
  stat=${stat##*) }
  [[ ${stat:0:1} != Z ]]
}

# Pids of live processes whose command line names the run directory (services and loops).
ours() {
  local d pid
  for d in /proc/[0-9]*; do
    pid=${d#/proc/}
    ((pid == $$ || pid == BASHPID)) && continue
    [[ $(tr '\0' ' ' 2>/dev/null <"$d/cmdline") == *"$run_dir/"* ]] || continue
    alive "$pid" && printf '%s ' "$pid"
  done
  return 0
}

ids=(robot-sim calibration motion perception grasp supervisor gateway)

# --- the command line itself
rc=0
"$cell" no-such-command >/dev/null 2>&1 || rc=$?
((rc == 2)) || fail "an unknown command exited with $rc, expected 2"
rc=0
"$cell" logs no-such-service >/dev/null 2>&1 || rc=$?
((rc == 2)) || fail "'logs no-such-service' exited with $rc, expected 2"

# --- up
"$cell" up || fail "'tools/cell up' exited with $?"
[[ -f $run_dir/ports ]] || fail "no $run_dir/ports after up"
grpc_port=$(awk -v id=$victim '$1 == id { print $2 }' "$run_dir/ports")
((grpc_port == 50052 + offset)) ||
  fail "ports file gives $victim gRPC port '$grpc_port', expected $((50052 + offset))"
for id in "${ids[@]}"; do
  [[ -s $run_dir/$id.pid && -s $run_dir/$id.loop.pid ]] || fail "pid files of $id missing"
  alive "$(cat "$run_dir/$id.pid")" || fail "$id (pid $(cat "$run_dir/$id.pid")) is not running"
done

out=$("$cell" up 2>&1) || fail "a second 'tools/cell up' exited with $?: $out"
[[ $out == *"already up"* ]] || fail "a second 'tools/cell up' did not say it is already up: $out"

# --- status: seven SERVING services
out=$("$cell" status 2>&1) || fail "'tools/cell status' exited with $? while up:"$'\n'"$out"
printf '%s\n' "$out"
serving=$(grep -cw SERVING <<<"$out" || true)
((serving == 7)) || fail "'tools/cell status' shows $serving SERVING lines, expected 7"
for id in "${ids[@]}"; do
  grep -w SERVING <<<"$out" | grep -qw -- "$id" || fail "status shows no SERVING line for $id"
done

# --- SIGKILL one service: SERVING again within 5 s, with a new pid, and the restart logged
old_pid=$(cat "$run_dir/$victim.pid")
kill -KILL "$old_pid"
t0=${EPOCHREALTIME/./}
back_us=
while :; do
  elapsed_us=$((${EPOCHREALTIME/./} - t0))
  new_pid=$(cat "$run_dir/$victim.pid" 2>/dev/null || true)
  if [[ $new_pid != "$old_pid" ]] && ! alive "$old_pid" &&
    "$cellctl" health "127.0.0.1:$grpc_port" --timeout-ms 200 >/dev/null 2>&1; then
    back_us=$elapsed_us
    break
  fi
  ((elapsed_us < 10000000)) || break
  sleep 0.1
done
[[ -n $back_us ]] || fail "$victim not SERVING again 10 s after SIGKILL"
back_s=$(printf '%d.%03d' $((back_us / 1000000)) $((back_us % 1000000 / 1000)))
note "$victim SERVING again ${back_s} s after SIGKILL (pid $old_pid -> $new_pid)"
((back_us <= 5000000)) || fail "$victim took ${back_s} s to be SERVING again, more than 5 s"
alive "$new_pid" || fail "the restarted $victim (pid $new_pid) is not running"

restart_line="$victim (pid $old_pid) killed by SIGKILL"
grep -qF "$restart_line" "$run_dir/cell.log" || fail "no '$restart_line' in cell.log"
grep -qF "$restart_line" "$run_dir/logs/$victim.log" || fail "no '$restart_line' in logs/$victim.log"
"$cell" logs "$victim" | grep -qF "$restart_line" ||
  fail "'tools/cell logs $victim' does not show the restart"

out=$("$cell" status 2>&1) || fail "'tools/cell status' exited with $? after the restart:"$'\n'"$out"

# --- down: nothing of ours left
pids=()
for f in "$run_dir"/*.pid; do pids+=("$(cat "$f")"); done
((${#pids[@]} == 14)) || fail "expected 14 pid files (7 services, 7 loops), found ${#pids[@]}"
"$cell" down || fail "'tools/cell down' exited with $?"
for pid in "${pids[@]}"; do
  ! alive "$pid" || fail "pid $pid ($(tr '\0' ' ' <"/proc/$pid/cmdline")) is alive after down"
done
left=$(ours)
[[ -z $left ]] || fail "processes with $run_dir in their command line are alive after down: $left"
rc=0
"$cellctl" health "127.0.0.1:$grpc_port" --timeout-ms 500 >/dev/null 2>&1 || rc=$?
((rc != 0)) || fail "$victim still answers health checks after down"

"$cell" down || fail "a second 'tools/cell down' exited with $?"
rc=0
"$cell" status >/dev/null 2>&1 || rc=$?
((rc != 0)) || fail "'tools/cell status' exited 0 with the cell down"

finished=1
note "PASS (restart after SIGKILL: ${back_s} s)"
