#!/usr/bin/env bash
# Regenerates every part type into a temp folder and compares it byte for byte with the
# committed part library. Usage: reproducible_test.sh CELL_PARTGEN PARTS_DIR
set -euo pipefail
gen=$1
committed=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$gen" --out "$tmp" > "$tmp/log.txt"
status=0
count=0
for f in $(cd "$tmp" && find . -type f ! -name log.txt | sort); do
  count=$((count + 1))
  if [ ! -f "$committed/$f" ]; then
    echo "missing in $committed: $f"; status=1; continue
  fi
  if ! cmp -s "$tmp/$f" "$committed/$f"; then
    echo "differs from the generator's output: $committed/$f"; status=1
  fi
  size=$(stat -c %s "$committed/$f")
  if [ "$size" -ge 1500000 ]; then
    echo "too large to commit ($size bytes): $committed/$f"; status=1
  fi
done
for f in $(cd "$committed" && find . -type f | sort); do
  [ -f "$tmp/$f" ] || { echo "not written by the generator: $committed/$f"; status=1; }
done
[ "$count" -ge 6 ] || { echo "generator wrote only $count files"; status=1; }
if [ $status -ne 0 ]; then
  echo "regenerate with: cell-partgen --out sim/assets/parts"
  exit 1
fi
echo "partgen_reproducible_test: $count files identical"
