#!/usr/bin/env bash
# Quadrature on exact geometry: meshes each model coarsely (about 10 elements across), then
# `nefem verify` at increasing order. Prints markdown tables (docs/RESULTS.md, issue 4).
# Errors are against the model's reference figures (closed forms for the built-ins, BRepGProp
# for files), and against a closed form where the file's README gives one that BRepGProp misses
# (sphere_bspline.brep: BRepGProp is 9.3e-12 off 4/3 pi 7^3): the "ref" column says which.
# Usage: scripts/quadrature_study.sh [build/bin/nefem] [out-dir] [model-name-regex]
set -euo pipefail
NEFEM=${1:-build/bin/nefem}
OUT=${2:-results/quadrature}
ONLY=${3:-.}
CAD=$(dirname "$0")/../tests/data/cad
mkdir -p "$OUT"
# model, size (about a tenth of the model's extent), closed-form volume and area (or -), and
# extra `nefem mesh` flags (plate_six_holes --heal: the drawing's figures, docs/RESULTS.md)
MODELS=(
  "builtin:sphere 0.2 - -"
  "builtin:torus 0.28 - -"
  "$CAD/cylinder.brep 30 - -"
  "$CAD/cone.brep 30 - -"
  "$CAD/torus.brep 80 - -"
  "$CAD/sphere_bspline.brep 1.4 1436.7550402417319 615.7521601035994"
  "$CAD/plate_six_holes.stp 18 - -"
  "$CAD/plate_six_holes.stp 18 530575.2220392306 70027.43338823081 --heal"
)
ORDERS="2 4 6 8 10 12 16 20 24"
field() { sed -n "s/.*\"$1\": \([^,}]*\).*/\1/p" | head -1; }
echo "| model | H | tets | curved | ref | straight-mesh vol. err | order | vol. rel. err | area rel. err | flux rel. err | min J ratio |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
for entry in "${MODELS[@]}"; do
  set -- $entry
  model=$1 size=$2 cvol=$3 carea=$4
  shift 4
  extra=("$@")
  name=$(basename "$model" | sed 's/builtin://')
  case " ${extra[*]} " in *" --heal "*) name="${name}_heal" ;; esac
  echo "$name" | grep -Eq "$ONLY" || continue
  mesh="$OUT/$name.nefem.h5"
  if ! "$NEFEM" mesh "$model" --size "$size" "${extra[@]}" -o "$mesh" --json --quiet > "$OUT/$name.mesh.json" 2> "$OUT/$name.mesh.err"; then
    echo "| $name | $size | - | - | - | - | - | mesh failed: $(head -c 200 "$OUT/$name.mesh.err" | tr '|\n' '/ ') | | | |"
    continue
  fi
  tets=$(python3 -c "import json;d=json.load(open('$OUT/$name.mesh.json'));print(d['volume']['tets'],d['volume']['curved_tets'])")
  for q in $ORDERS; do
    "$NEFEM" verify "$mesh" --order "$q" --json --quiet > "$OUT/$name.verify.$q.json"
    python3 - "$OUT/$name.verify.$q.json" "$name" "$size" "$tets" "$q" "$cvol" "$carea" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
tets, curved = sys.argv[4].split()
vol, area = d['volume'], d['area']
ref, sv, ev, ea = "model", vol['straight_rel_error'], vol['rel_error'], area['rel_error']
if sys.argv[6] != "-":
    cv, ca = float(sys.argv[6]), float(sys.argv[7])
    ref = "closed form"
    sv = abs(vol['straight'] - cv) / cv if 'straight' in vol else abs((1 + sv) * vol['exact'] - cv) / cv
    ev, ea = abs(vol['nefem'] - cv) / cv, abs(area['nefem'] - ca) / ca
print(f"| {sys.argv[2]} | {sys.argv[3]} | {tets} | {curved} | {ref} | {sv:.2e} | {sys.argv[5]} | "
      f"{ev:.1e} | {ea:.1e} | {d['flux']['rel_error']:.1e} | {d['jacobians']['min_ratio']:.2g} |")
PY
  done
done
