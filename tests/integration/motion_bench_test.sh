#!/usr/bin/env bash
# cell-bench's motion planning suites end to end on small sets: `mbm` on the first 20 problems of
# one MotionBenchMaker scene folder (no baseline), `motion` on 20 generated cell motions. Checks
# the JSON keys of bench.md and the success bars (mbm >= 0.95 on the subset, motion 1.0), and
# that a missing problem folder exits 2.
set -uo pipefail
root=${1:-$(cd "$(dirname "$0")/../.." && pwd)}
bin=${2:-$root/build/bin}
data=${CELL_MBM_DATA:-${CELL_TESTDATA_DIR:-$root/../shared/testdata}/mbm}
exe=$bin/cell-bench
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
[ -x "$exe" ] || { echo "FAIL: $exe missing"; exit 1; }
if [ ! -f "$data/panda/panda.urdf" ]; then
  echo "FAIL: no MotionBenchMaker data at $data (set CELL_TESTDATA_DIR)"; exit 1
fi
fail=0

# check FILE SUITE MIN_SUCCESS KEY...: every key present, success_rate >= MIN_SUCCESS.
check() {
  node -e '
    const [file, suite, min, ...keys] = process.argv.slice(1);
    const j = JSON.parse(require("fs").readFileSync(file, "utf8"));
    const missing = keys.filter((k) => !(k.split(".").reduce((o, p) => o && o[p], j) !== undefined));
    if (j.suite !== suite || missing.length) {
      console.log(`FAIL ${suite}: missing keys ${missing.join(", ")}`); process.exit(1);
    }
    if (!(j.success_rate >= Number(min))) {
      console.log(`FAIL ${suite}: success_rate ${j.success_rate} < ${min}; failures: ` +
                  JSON.stringify(j.failures)); process.exit(1);
    }
    console.log(`ok - ${suite}: ${j.problems} problems, success_rate ${j.success_rate}, ` +
                `plan_ms_p50 ${j.plan_ms_p50.toFixed(3)}`);' "$@" || fail=1
}

if ! timeout 120 "$exe" mbm --robot "$data/panda/panda.urdf" --srdf "$data/panda/panda.srdf" \
    --problems "$data/problems/box_panda" --limit 20 --baseline none --json "$tmp/mbm.json" \
    >"$tmp/mbm.out" 2>&1; then
  echo "FAIL mbm: exit code $?"; cat "$tmp/mbm.out"; fail=1
else
  check "$tmp/mbm.json" mbm 0.95 problems success_rate plan_ms_p50 plan_ms_p95 total_ms_p50 \
    validate_ms_p50 per_scene.box_panda.success_rate per_scene.box_panda.plan_ms_p95
  node -e 'const j = require(process.argv[1]); process.exit(j.problems === 20 ? 0 : 1)' \
    "$tmp/mbm.json" || { echo "FAIL mbm: expected 20 problems"; fail=1; }
fi

if ! timeout 120 "$exe" motion --problems 20 --root "$root" --json "$tmp/motion.json" \
    >"$tmp/motion.out" 2>&1; then
  echo "FAIL motion: exit code $?"; cat "$tmp/motion.out"; fail=1
else
  check "$tmp/motion.json" motion 1.0 problems success_rate plan_ms_p50 plan_ms_p95 \
    duration_over_lower_bound_p50 duration_over_lower_bound_p95 per_kind.pick.success_rate \
    per_kind.fixture.duration_over_lower_bound_p50
fi

out=$(timeout 20 "$exe" mbm --robot "$data/panda/panda.urdf" --problems "$tmp/none" 2>&1); rc=$?
if [ $rc -ne 2 ] || ! grep -q "$tmp/none" <<<"$out"; then
  echo "FAIL mbm missing folder: exit $rc, output: $out"; fail=1
else
  echo "ok - mbm missing folder: exit 2: $out"
fi
exit $fail
