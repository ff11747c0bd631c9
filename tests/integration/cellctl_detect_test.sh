#!/usr/bin/env bash
# `cellctl detect` against the real cell-robot-sim and cell-perception on free ports: it
# captures a frame, calls DetectParts and prints a table; --json prints the response as JSON,
# --png writes the camera image with the detections drawn; an unreachable perception service is
# an error naming the address.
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
for exe in cell-robot-sim cell-perception cellctl; do
  [ -x "$bin/$exe" ] || { echo "FAIL: $bin/$exe missing"; exit 1; }
done

"$bin/cell-robot-sim" --config "$root/config/robot-sim.yaml" --grpc-address 127.0.0.1:0 \
  --metrics-address 127.0.0.1:0 --ready-file "$tmp/sim.json" >"$tmp/sim.log" 2>&1 &
pids+=($!)
"$bin/cell-perception" --config "$root/config/perception.yaml" --grpc-address 127.0.0.1:0 \
  --metrics-address 127.0.0.1:0 --model-cache-dir "$tmp/cache" --ready-file "$tmp/perc.json" \
  >"$tmp/perc.log" 2>&1 &
pids+=($!)
port() {  # ready file -> gRPC port, waiting up to 60 s
  for _ in $(seq 600); do
    if [ -s "$1" ]; then grep -o '"grpc_port": *[0-9]*' "$1" | grep -o '[0-9]*$'; return 0; fi
    sleep 0.1
  done
  return 1
}
sim_port=$(port "$tmp/sim.json") || { echo "FAIL: robot-sim not ready"; cat "$tmp/sim.log"; exit 1; }
perc_port=$(port "$tmp/perc.json") || { echo "FAIL: perception not ready"; cat "$tmp/perc.log"; exit 1; }
detect=("$bin/cellctl" detect --robot "127.0.0.1:$sim_port" --perception "127.0.0.1:$perc_port"
        --cell "$root/sim/assets/cell/cell.yaml" --parts-dir "$root/sim/assets/parts")

# The part models are built in the background after SERVING: retry while they load.
ok=0
for _ in $(seq 120); do
  if "${detect[@]}" >"$tmp/table.txt" 2>"$tmp/table.err"; then ok=1; break; fi
  grep -q 'loading' "$tmp/table.err" || break
  sleep 0.5
done
if [ $ok -ne 1 ]; then
  echo "FAIL detect: $(cat "$tmp/table.err")"; fail=1
elif ! grep -qE 'OK|NO_PART_FOUND|NONE_PICKABLE' "$tmp/table.txt"; then
  echo "FAIL detect: no outcome in the table:"; cat "$tmp/table.txt"; fail=1
else
  echo "ok - detect prints a table: $(head -1 "$tmp/table.txt")"
fi

if ! "${detect[@]}" --json >"$tmp/out.json" 2>"$tmp/json.err"; then
  echo "FAIL detect --json: $(cat "$tmp/json.err")"; fail=1
elif ! node -e 'const j = JSON.parse(require("fs").readFileSync(process.argv[1], "utf8"));
                if (!("outcome" in j)) process.exit(1);' "$tmp/out.json"; then
  echo "FAIL detect --json: not JSON with an outcome:"; head -c 400 "$tmp/out.json"; fail=1
else
  echo "ok - detect --json"
fi

if ! "${detect[@]}" --png "$tmp/detect.png" >/dev/null 2>"$tmp/png.err"; then
  echo "FAIL detect --png: $(cat "$tmp/png.err")"; fail=1
elif [ "$(head -c 4 "$tmp/detect.png" | od -An -tx1 | tr -d ' ')" != "89504e47" ]; then
  echo "FAIL detect --png: $tmp/detect.png is not a PNG"; fail=1
else
  echo "ok - detect --png writes a PNG ($(stat -c %s "$tmp/detect.png") bytes)"
fi

# Unreachable perception: an error naming the address, not a hang.
out=$(timeout 30 "$bin/cellctl" detect --robot "127.0.0.1:$sim_port" --perception 127.0.0.1:1 \
      --timeout-ms 2000 --cell "$root/sim/assets/cell/cell.yaml" 2>&1); rc=$?
if [ $rc -eq 0 ] || ! grep -qF '127.0.0.1:1' <<<"$out"; then
  echo "FAIL unreachable perception: exit $rc, output: $out"; fail=1
else
  echo "ok - unreachable perception: exit $rc: $(head -1 <<<"$out")"
fi
exit $fail
