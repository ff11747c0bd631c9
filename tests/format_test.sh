#!/usr/bin/env bash
# The project's own C++ sources follow .clang-format (style.md §13).
set -uo pipefail
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
cd "$root"
fmt=$(command -v clang-format-14 || command -v clang-format) || { echo "clang-format missing"; exit 1; }
mapfile -t files < <(git ls-files '*.cc' '*.h' 2>/dev/null || find services sim tools tests -name '*.cc' -o -name '*.h')
[ ${#files[@]} -gt 0 ] || { echo "no sources found"; exit 1; }
if ! "$fmt" --dry-run -Werror "${files[@]}"; then
  echo "format_test: run '$fmt -i' on the files above"; exit 1
fi
echo "format_test: ${#files[@]} files formatted"
