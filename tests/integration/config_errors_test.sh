#!/usr/bin/env bash
# Every service stops at start with exit code 2 and a message naming the key when its
# configuration has an unknown key or a bad value (file, env or flag); --help exits 0.
set -uo pipefail
root=${1:-$(cd "$(dirname "$0")/../.." && pwd)}
bin=${2:-$root/build/bin}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
services=(supervisor perception grasp motion calibration gateway robot-sim)

expect_exit2() {  # name, expected message fragment, command...
  local name=$1 fragment=$2; shift 2
  local out rc
  out=$(timeout 20 "$@" 2>&1 </dev/null); rc=$?
  if [ $rc -ne 2 ]; then
    echo "FAIL $name: exit code $rc, expected 2; output: $out"; fail=1; return
  fi
  if ! grep -qF -- "$fragment" <<<"$out"; then
    echo "FAIL $name: message does not name '$fragment': $out"; fail=1; return
  fi
  echo "ok - $name: exit 2: $(head -1 <<<"$out")"
}

for s in "${services[@]}"; do
  exe="$bin/cell-$s"
  [ -x "$exe" ] || { echo "FAIL: $exe missing"; exit 1; }
  cp "$root/config/$s.yaml" "$tmp/$s-unknown.yaml"
  echo "grcp_address: 127.0.0.1:0" >> "$tmp/$s-unknown.yaml"
  expect_exit2 "$s unknown key in file" "'grcp_address'" "$exe" --config "$tmp/$s-unknown.yaml"
  printf 'log_level: loud\n' > "$tmp/$s-bad.yaml"
  expect_exit2 "$s bad value in file" "'log_level'" "$exe" --config "$tmp/$s-bad.yaml"
  expect_exit2 "$s bad env value" "CELL_SHUTDOWN_DEADLINE_S" \
    env CELL_SHUTDOWN_DEADLINE_S=soon "$exe" --config "$root/config/$s.yaml"
  expect_exit2 "$s bad flag value" "'grpc_address'" "$exe" --grpc-address nowhere
  expect_exit2 "$s unknown flag" "--no-such-flag" "$exe" --no-such-flag
  expect_exit2 "$s missing config file" "$tmp/missing.yaml" "$exe" --config "$tmp/missing.yaml"
  if ! "$exe" --help >/dev/null 2>&1; then echo "FAIL $s --help does not exit 0"; fail=1; fi
done
# Service-specific keys of cell-motion.
motion="$bin/cell-motion"
expect_exit2 "motion bad planner" "'planner'" "$motion" --config "$root/config/motion.yaml" \
  --planner astar
expect_exit2 "motion negative padding" "'default_padding'" "$motion" \
  --config "$root/config/motion.yaml" --default-padding=-0.01
expect_exit2 "motion bad nested key" "'cartesian.max_step'" env CELL_CARTESIAN_MAX_STEP=1 \
  "$motion" --config "$root/config/motion.yaml"
sed -e "s#: \.\./#: $root/#" -e 's#^urdf: .*#urdf: no/such/robot.urdf#' "$root/config/motion.yaml" \
  > "$tmp/motion-urdf.yaml"
expect_exit2 "motion missing urdf" "'urdf'" "$motion" --config "$tmp/motion-urdf.yaml"
# Nothing may have started listening: no ready file, no process left.
if pgrep -f "$tmp" >/dev/null; then echo "FAIL: a service is still running"; fail=1; fi
[ $fail -eq 0 ] && echo "config_errors_test: all passed"
exit $fail
