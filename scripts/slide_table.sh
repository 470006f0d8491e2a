#!/usr/bin/env bash
# GS-point sliding (RemeshOptions::slide) on and off, one row per model of the surface table:
#   scripts/slide_table.sh [build/bin/nefem] > table.md
# Each row runs `nefem mesh MODEL --size H --stage surface --json` with and without --no-slide:
# the worst cell of a traversing triangle (4 sqrt3 A / sum l^2 of its corners' straight
# triangle), the worst cell Jacobian ratio (order 16), the slides made and the remesher's time.
set -uo pipefail
cd "$(dirname "$0")/.."
nefem=${1:-build/bin/nefem}
source scripts/surface_rows.sh  # rows=(...), and a scratch folder $out
echo "| model | H | GS-points | slides | worst cell: fixed -> slid | worst Jacobian ratio: fixed -> slid | min edge: fixed -> slid | remesh s: fixed -> slid |"
echo "|---|---|---|---|---|---|---|---|"
for r in "${rows[@]}"; do
  parse_row "$r"
  ok=1
  for mode in fixed slid; do
    flag=()
    [[ $mode == fixed ]] && flag=(--no-slide)
    # shellcheck disable=SC2086
    "$nefem" mesh "$model" "${sizearg[@]}" $rest "${flag[@]}" --stage surface --json --quiet \
      -o "$out/m.nefem.h5" >"$out/$mode.json" 2>"$out/err.txt" || ok=0
  done
  if [[ $ok == 1 ]]; then
    python3 - "$out/fixed.json" "$out/slid.json" "$model $rest" "$size" <<'PY'
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
na, nb = a["nefem_surface"], b["nefem_surface"]
print(f"| {sys.argv[3].strip()} | {sys.argv[4]} | {nb['gs_points']} | {nb['slides']} | "
      f"{na['min_cell_quality']:.4f} -> {nb['min_cell_quality']:.4f} | "
      f"{na['min_cell_jacobian_ratio']:.4f} -> {nb['min_cell_jacobian_ratio']:.4f} | "
      f"{na['min_normalized_edge']:.4f} -> {nb['min_normalized_edge']:.4f} | "
      f"{a['timings']['remesh']:.2f} -> {b['timings']['remesh']:.2f} |")
PY
  else
    echo "| $model $rest | $size | failed: $(tail -1 "$out/err.txt" | cut -c1-120) | | | | | |"
  fi
done
