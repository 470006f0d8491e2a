#!/usr/bin/env bash
# The NEFEM surface remesher against Gmsh's standard surface mesh, one row per model:
#   scripts/surface_table.sh [build/bin/nefem] > table.md
# Each row is `nefem mesh MODEL --size H --stage surface --json` (H ending in .json: --spacing H);
# NEFEM_EXTRA="--trim-cubics", say, adds options to every row.
set -uo pipefail
cd "$(dirname "$0")/.."
nefem=${1:-build/bin/nefem}
source scripts/surface_rows.sh  # rows=(...), and a scratch folder $out
echo "| model | H | Gmsh min | nefem min | nefem max | triangles FEM -> NEFEM | traversing | GS-points | area rel. error | worst face (order 16) | worst face / allowed | short edges left |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
for r in "${rows[@]}"; do
  parse_row "$r"
  # shellcheck disable=SC2086
  if "$nefem" mesh "$model" "${sizearg[@]}" $rest ${NEFEM_EXTRA:-} --stage surface --json --quiet -o "$out/m.nefem.h5" >"$out/j.json" 2>"$out/err.txt"; then
    python3 - "$out/j.json" "$model $rest" "$size" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); n = d["nefem_surface"]; f = d["fem_surface"]
print(f"| {sys.argv[2].strip()} | {sys.argv[3]} | {f['min_normalized_edge']:.4f} | {n['min_normalized_edge']:.4f} | "
      f"{n['max_normalized_edge']:.3f} | {f['triangles']} -> {n['triangles']} | {n['traversing']} | {n['gs_points']} | "
      f"{n['area_rel_error']:.1e} | {n['max_face_area_rel_error']:.1e} (face {n['worst_face']}) | "
      f"{n['max_face_error_ratio']:.2g} (face {n['worst_ratio_face']}) | {len(n['blocked'])} |")
PY
  else
    echo "| $model $rest | $size | failed (exit $?): $(tail -1 "$out/err.txt" | cut -c1-120) | | | | | | | | | |"
  fi
done
