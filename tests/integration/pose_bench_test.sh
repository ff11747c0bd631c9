#!/usr/bin/env bash
# cell-bench's `pose` suite end to end, cheaply: 3 trials of PCL's milk carton in its cluttered
# Kinect scene without the (slow) baselines, checking the JSON keys of bench.md, that every
# trial succeeds within the default 5 mm ADD-S, and that `--json -` keeps stdout pure JSON;
# then the bad-input cases exit 2 with a message naming the option.
set -uo pipefail
root=${1:-$(cd "$(dirname "$0")/../.." && pwd)}
bin=${2:-$root/build/bin}
data=${CELL_TESTDATA_DIR:-$root/../shared/testdata}/pcl
exe=$bin/cell-bench
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
[ -x "$exe" ] || { echo "FAIL: $exe missing"; exit 1; }
model=$data/milk.pcd
scene=$data/milk_cartoon_all_small_clorox.pcd
if [ ! -f "$model" ] || [ ! -f "$scene" ]; then
  echo "FAIL: no PCL test data at $data (set CELL_TESTDATA_DIR)"; exit 1
fi
fail=0

if ! timeout 300 "$exe" pose --model "$model" --scene "$scene" --trials 3 --baselines none \
    --json - >"$tmp/pose.json" 2>"$tmp/pose.err"; then
  echo "FAIL pose: exit code $?"; cat "$tmp/pose.err"; fail=1
else
  node -e '
    const j = JSON.parse(require("fs").readFileSync(process.argv[1], "utf8"));
    const keys = ["trials", "success_rate", "add_s_mm_p50", "time_ms_p50", "time_ms_p95",
                  "method", "baselines", "seed"];
    const missing = keys.filter((k) => !(k in j));
    if (j.suite !== "pose" || missing.length) {
      console.log(`FAIL pose: missing keys ${missing.join(", ")}`); process.exit(1);
    }
    if (j.trials !== 3 || j.method !== "ppf" || Object.keys(j.baselines).length !== 0) {
      console.log(`FAIL pose: trials ${j.trials}, method ${j.method}, baselines ` +
                  JSON.stringify(j.baselines)); process.exit(1);
    }
    if (!(j.success_rate >= 1.0) || !(j.add_s_mm_p50 <= 5)) {
      console.log(`FAIL pose: success_rate ${j.success_rate}, add_s_mm_p50 ${j.add_s_mm_p50}; ` +
                  JSON.stringify(j.failures)); process.exit(1);
    }
    console.log(`ok - pose: 3 trials, success_rate ${j.success_rate}, add_s_mm_p50 ` +
                `${j.add_s_mm_p50.toFixed(2)}, time_ms_p50 ${j.time_ms_p50.toFixed(1)}`);' \
    "$tmp/pose.json" || { fail=1; cat "$tmp/pose.err"; }
fi

# expect_2 OPTION ARGS...: exit code 2 and OPTION named on stderr.
expect_2() {
  local option=$1; shift
  out=$(timeout 60 "$exe" pose "$@" 2>&1 >/dev/null); rc=$?
  if [ $rc -ne 2 ] || ! grep -q -- "$option" <<<"$out"; then
    echo "FAIL pose $*: exit $rc, output: $out"; fail=1
  else
    echo "ok - pose bad input ($option): exit 2: $out"
  fi
}
touch "$tmp/scene.xyz"
printf '1 0 0 0\n0 1 0 0\n0 0 1 0\n' >"$tmp/short.txt"
expect_2 --model --model "$tmp/none.pcd" --scene "$scene"
expect_2 --scene --model "$model" --scene "$tmp/none.pcd"
expect_2 --scene --model "$model" --scene "$tmp/scene.xyz"
expect_2 --trials --model "$model" --scene "$scene" --trials 0
expect_2 --noise-mm --model "$model" --scene "$scene" --noise-mm -1
expect_2 --baselines --model "$model" --scene "$scene" --baselines halcon
expect_2 --estimator --model "$model" --scene "$scene" --estimator sift
expect_2 --reference --model "$model" --scene "$scene" --reference "$tmp/short.txt"
exit $fail
