#!/usr/bin/env bash
# The NEFEM volume mesh (remesher + layer + TetGen) against Gmsh's standard volume mesh of the
# same CAD and spacing, one row per model:
#   scripts/volume_table.sh [build/bin/nefem] > table.md
# Each row is `nefem mesh MODEL --size H [--farfield ...] --method nefem --baseline --json` (H ending in .json: --spacing H), then
# `nefem verify` on the file (NEFEM_EXTRA="--trim-cubics", say, adds options to every row). Min normalised edges are against the spacing as given (not the one
# refined around invalid tets).
set -uo pipefail
cd "$(dirname "$0")/.."
nefem=${1:-build/bin/nefem}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
rows=(
  "builtin:plate-cylinders 0.4 --farfield box:10"
  "builtin:plate-cylinders 0.2 --farfield box:10"
  "builtin:plate-cylinders 0.4"
  "builtin:cylinder 0.5"
  "builtin:torus 0.3"
  "builtin:sphere 0.35"
  "tests/data/cad/pump_nut.brep 8"
  "tests/data/cad/screw.step 3"
  "builtin:blunt-wing examples/spacing/blunt_wing.json --farfield box:5"
)
echo "| model | H | Gmsh tets | Gmsh min | nefem tets | layer tets | traversing | nefem min | factor | respaced tets | volume rel. error | min Jacobian ratio | time (s) |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for r in "${rows[@]}"; do
  read -r model size rest <<<"$r"
  # H is --size H, or a spacing file (--spacing FILE) when it ends in .json.
  sizearg=(--size "$size")
  [[ $size == *.json ]] && sizearg=(--spacing "$size")
  # shellcheck disable=SC2086
  if "$nefem" mesh "$model" "${sizearg[@]}" $rest ${NEFEM_EXTRA:-} --method nefem --baseline --json --quiet -o "$out/m.nefem.h5" \
    >"$out/j.json" 2>"$out/err.txt" && "$nefem" verify "$out/m.nefem.h5" --json --quiet >"$out/v.json" 2>>"$out/err.txt"; then
    python3 - "$model" "$size $rest" "$out/j.json" "$out/v.json" <<'PY'
import json, sys
j, v = json.load(open(sys.argv[3])), json.load(open(sys.argv[4]))
b, m, l = j["baseline"], j["volume"], j["layer"]
print(f"| {sys.argv[1]} | {sys.argv[2].strip()} | {b['tets']} | {b['min_normalized_edge']:.4f} | {m['tets']} | "
      f"{m['layer_tets']} | {l['traversing']} | {m['min_normalized_edge']:.4f} | {j['increase_factor']:.2f} | "
      f"{j['refined_tets']} | {v['volume']['rel_error']:.2g} | {j['validity']['min_jacobian_ratio']:.3g} | "
      f"{j['timings']['total']:.1f} |")
PY
  else
    echo "| $model | $size $rest | failed: $(tail -1 "$out/err.txt" | cut -c1-200 | tr '|' '/') | | | | | | | | | | |"
  fi
done
