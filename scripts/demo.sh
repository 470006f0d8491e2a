#!/usr/bin/env bash
# ./run demo: what the tool does today, end to end, written under results/.
# Grows with the pipeline: info now; mesh, verify and pictures as those stages land.
set -euo pipefail
NEFEM=$1
OUT=$2
mkdir -p "$OUT"
report="$OUT/report.md.tmp"
{
  echo "# nefem demo report"
  echo
  echo "B-rep summaries (\`nefem info\`), as in the paper's Tables 1 and 3."
  echo
} > "$report"
run_info() {  # name, then nefem info arguments
  local name=$1; shift
  echo "[demo] nefem info $*" >&2
  "$NEFEM" info "$@" --json > "$OUT/info-$name.json.tmp"
  mv "$OUT/info-$name.json.tmp" "$OUT/info-$name.json"
  { echo '```'; "$NEFEM" info "$@"; echo '```'; echo; } >> "$report"
}
for m in plate-cylinders blunt-wing sphere torus cylinder; do run_info "$m" "builtin:$m"; done
run_info plate-cylinders-farfield builtin:plate-cylinders --farfield box:10
mv "$report" "$OUT/report.md"
cat "$OUT/report.md"
echo "[demo] wrote $OUT/report.md and $OUT/info-*.json" >&2
