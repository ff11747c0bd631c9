#!/usr/bin/env bash
# The configure-time check refuses a core library that reaches gRPC, even through another target.
set -uo pipefail
root=${1:-$(cd "$(dirname "$0")/../.." && pwd)}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
out=$(cmake -S "$root/tests/cmake/bad_core" -B "$tmp" -DCELL_SOURCE_DIR="$root" 2>&1); rc=$?
if [ $rc -eq 0 ]; then echo "FAIL: a core linking gRPC configured fine"; exit 1; fi
if ! grep -q "core library cell_bad_core links" <<<"$out"; then
  echo "FAIL: configure failed for another reason:"; echo "$out"; exit 1
fi
if grep -q "cell_good_core links" <<<"$out"; then echo "FAIL: good core flagged"; exit 1; fi
echo "ok - core check refuses cell_bad_core and accepts cell_good_core"
