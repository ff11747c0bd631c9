#!/usr/bin/env bash
# cell-bench's perception suite end to end on a small set: 2 simulated bins of 8 brackets,
# DetectParts on each, scored against the simulator's truth. Checks the JSON keys of bench.md
# (and the suite's own), that the rates are fractions, that the detector returned something and
# got at least one of the two top picks right, that --png-dir wrote one PNG overlay per scene,
# and that bad options exit 2 naming the option.
set -uo pipefail
root=${1:-$(cd "$(dirname "$0")/../.." && pwd)}
bin=${2:-$root/build/bin}
exe=$bin/cell-bench
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
[ -x "$exe" ] || { echo "FAIL: $exe missing"; exit 1; }
fail=0

if ! timeout 400 "$exe" perception --scenes 2 --parts 8 --root "$root" --seed 3 \
    --png-dir "$tmp/png" --cache-dir "$tmp/cache" --json "$tmp/p.json" >"$tmp/p.out" 2>&1; then
  echo "FAIL perception: exit code $?"; cat "$tmp/p.out"; fail=1
else
  node -e '
    const j = JSON.parse(require("fs").readFileSync(process.argv[1], "utf8"));
    const keys = ["scenes", "parts", "top_pick_success_rate", "recall", "recall_with_rejected",
                  "time_ms_p50", "time_ms_p95", "mean_instances", "mean_rejected", "failures",
                  "per_scene", "calibration", "stage_ms_mean.total", "outcomes", "estimator"];
    const missing = keys.filter((k) => k.split(".").reduce((o, p) => o && o[p], j) === undefined);
    const bad = [];
    if (j.suite !== "perception" || missing.length) bad.push(`missing keys ${missing.join(", ")}`);
    if (j.scenes !== 2 || j.parts !== 8 || (j.per_scene || []).length !== 2) bad.push("not 2 scenes of 8");
    for (const k of ["top_pick_success_rate", "recall", "recall_with_rejected"]) {
      if (!(j[k] >= 0 && j[k] <= 1)) bad.push(`${k} ${j[k]} not in [0, 1]`);
    }
    if (!(j.time_ms_p50 > 0 && j.time_ms_p95 >= j.time_ms_p50)) bad.push("times");
    if (!(j.mean_instances > 0)) bad.push("no instance returned in either bin");
    if (!(j.top_pick_success_rate >= 0.5)) bad.push(`top_pick_success_rate ${j.top_pick_success_rate}`);
    if (bad.length) {
      console.log(`FAIL perception: ${bad.join("; ")}; failures ${JSON.stringify(j.failures)}`);
      process.exit(1);
    }
    console.log(`ok - perception: ${j.scenes} scenes, top_pick_success_rate ` +
                `${j.top_pick_success_rate}, recall ${j.recall.toFixed(3)}, time_ms_p50 ` +
                `${j.time_ms_p50.toFixed(1)}`);' "$tmp/p.json" || { cat "$tmp/p.out"; fail=1; }
  for s in 000 001; do
    f=$tmp/png/scene_$s.png
    if [ "$(head -c 8 "$f" 2>/dev/null | od -An -tx1 | tr -d ' \n')" != "89504e470d0a1a0a" ]; then
      echo "FAIL perception: $f is not a PNG"; fail=1
    fi
  done
  [ $fail -eq 0 ] && echo "ok - perception: overlays $tmp/png/scene_000.png, scene_001.png"
fi

# bad_option ARGS... EXPECTED_TEXT: exit 2 and the message names the option.
bad_option() {
  local want=${*: -1}
  local out rc
  out=$(timeout 60 "$exe" perception "${@:1:$#-1}" 2>&1); rc=$?
  if [ $rc -ne 2 ] || ! grep -q -- "$want" <<<"$out"; then
    echo "FAIL perception ${*:1:$#-1}: exit $rc, output: $out"; fail=1
  else
    echo "ok - perception ${*:1:$#-1}: exit 2: $(head -1 <<<"$out")"
  fi
}
bad_option --root "$root" --estimator bogus --estimator
bad_option --root "$root" --scenes 0 --scenes
bad_option --root "$root" --parts 99 --parts
bad_option --root "$tmp/none" --root
exit $fail
