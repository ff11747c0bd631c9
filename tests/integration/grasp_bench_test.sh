#!/usr/bin/env bash
# cell-bench's grasp suite end to end on a small set: 2 simulated bins of 8 brackets through the
# real detector and grasp planner, the best grasp of each executed in the simulator and judged
# by its truth. Checks the JSON keys of bench.md (and the suite's own), that the rates are
# fractions, that the shakes add up, that the planner generated and returned candidates and timed itself, that every
# scene has a result, and that bad options exit 2 naming the option.
set -uo pipefail
root=${1:-$(cd "$(dirname "$0")/../.." && pwd)}
bin=${2:-$root/build/bin}
exe=$bin/cell-bench
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
[ -x "$exe" ] || { echo "FAIL: $exe missing"; exit 1; }
fail=0

if ! timeout 600 "$exe" grasp --scenes 2 --parts 8 --root "$root" --seed 7 --rejected 5 \
    --json "$tmp/g.json" >"$tmp/g.out" 2>&1; then
  echo "FAIL grasp: exit code $?"; cat "$tmp/g.out"; fail=1
else
  node -e '
    const j = JSON.parse(require("fs").readFileSync(process.argv[1], "utf8"));
    const keys = ["scenes", "parts", "grasp_success_rate", "time_ms_p50", "time_ms_p95",
                  "reachability_ms_p50", "plan_pick_ms_p50", "candidates_generated_p50",
                  "rejections", "failure_kinds", "failures", "per_scene", "base_pose",
                  "no_grasp_first_look_rate", "shakes_total", "max_shakes"];
    const missing = keys.filter((k) => !(k in j));
    const bad = [];
    if (j.suite !== "grasp" || missing.length) bad.push(`missing keys ${missing.join(", ")}`);
    if (j.scenes !== 2 || j.parts !== 8 || (j.per_scene || []).length !== 2) bad.push("not 2 scenes of 8");
    if (!(j.grasp_success_rate >= 0 && j.grasp_success_rate <= 1)) bad.push("rate not a fraction");
    if (!(j.time_ms_p50 > 0 && j.time_ms_p95 >= j.time_ms_p50)) bad.push("times");
    if (!(j.candidates_generated_p50 > 0)) bad.push("no candidate generated");
    for (const s of j.per_scene) if (!s.result) bad.push(`scene ${s.scene} has no result`);
    const shaken = j.per_scene.reduce((n, s) => n + (s.shakes || 0), 0);
    if (j.shakes_total !== shaken || j.max_shakes !== 6) bad.push("shakes_total is not the sum over the scenes");
    if (bad.length) {
      console.log(`FAIL grasp: ${bad.join("; ")}; failures ${JSON.stringify(j.failures)}`);
      process.exit(1);
    }
    console.log(`ok - grasp: ${j.scenes} scenes, grasp_success_rate ${j.grasp_success_rate}, ` +
                `time_ms_p50 ${j.time_ms_p50.toFixed(1)}, results ` +
                j.per_scene.map((s) => s.result).join(", "));' "$tmp/g.json" || { cat "$tmp/g.out"; fail=1; }
fi

# bad_option ARGS... EXPECTED_TEXT: exit 2 and the message names the option.
bad_option() {
  local want=${*: -1}
  local out rc
  out=$(timeout 60 "$exe" grasp "${@:1:$#-1}" 2>&1); rc=$?
  if [ $rc -ne 2 ] || ! grep -q -- "$want" <<<"$out"; then
    echo "FAIL grasp ${*:1:$#-1}: exit $rc, output: $out"; fail=1
  else
    echo "ok - grasp ${*:1:$#-1}: exit 2: $(head -1 <<<"$out")"
  fi
}
bad_option --root "$root" --scenes 0 --scenes
bad_option --root "$root" --parts 99 --parts
bad_option --root "$root" --base nowhere --base
bad_option --root "$root" --max-shakes -1 --max-shakes
bad_option --root "$root" --max-out-of-view 1.5 --max-out-of-view
bad_option --root "$root" --max-approach-tilt 0 --max-approach-tilt
bad_option --root "$tmp/none" --root
exit $fail
