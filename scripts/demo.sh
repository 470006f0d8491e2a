#!/usr/bin/env bash
# ./run demo: the built-in plate-cylinders model in a farfield box, meshed, verified and drawn.
# Writes under results/: the mesh (.nefem.h5 + .xdmf for ParaView), PNG pictures, JSON outputs
# and report.md.
set -euo pipefail
NEFEM=$1
OUT=$2
mkdir -p "$OUT"
MODEL=builtin:plate-cylinders
MESH="$OUT/plate-cylinders.nefem.h5"
echo "[demo] 1/5 B-rep summary of $MODEL (the paper's Table 1)" >&2
"$NEFEM" info "$MODEL" --json > "$OUT/info.json"
echo "[demo] 2/5 mesh the flow domain in a farfield box (K = 10), h = 0.4 on the body" >&2
"$NEFEM" mesh "$MODEL" --farfield box:10 --size 0.4 --baseline --order 4 -o "$MESH" --json > "$OUT/mesh.json"
echo "[demo] 3/5 verify: volume, area, flux, Jacobians, conformity" >&2
"$NEFEM" verify "$MESH" --json > "$OUT/verify.json"
echo "[demo] 4/5 pictures" >&2
"$NEFEM" render "$MESH" --view surface -o "$OUT/surface.png" --quiet
"$NEFEM" render "$MESH" --view clip -o "$OUT/clip.png" --quiet
"$NEFEM" render "$MESH" --view layer -o "$OUT/curved.png" --quiet
echo "[demo] 5/5 report" >&2
{
  echo "# nefem demo: plate-cylinders in a farfield box"
  echo
  echo "Commands (from the project root, after ./run build):"
  echo
  echo '```'
  echo "build/bin/nefem info $MODEL"
  echo "build/bin/nefem mesh $MODEL --farfield box:10 --size 0.4 --baseline --order 4 -o $MESH"
  echo "build/bin/nefem verify $MESH"
  echo "build/bin/nefem render $MESH --view surface|clip|layer -o F.png"
  echo '```'
  echo
  echo "## B-rep"
  echo '```'
  "$NEFEM" info "$MODEL"
  echo '```'
  echo "## Mesh"
  echo '```'
  "$NEFEM" verify "$MESH" --quiet
  echo '```'
  echo
  echo "Mesh figures (JSON): mesh.json. Verification: verify.json. ParaView: open $(basename "${MESH%.nefem.h5}").xdmf."
  echo "Pictures: surface.png (boundary by CAD face), clip.png (cut at the mid-plane; straight tets grey,"
  echo "curved orange/red), curved.png (the curved tets around the body)."
  echo
  echo "The NEFEM remesher (traversing elements) is not in yet: this mesh is the standard Gmsh mesh"
  echo "with exact curved boundary elements, so its min normalised edge is the FEM figure."
} > "$OUT/report.md.tmp"
mv "$OUT/report.md.tmp" "$OUT/report.md"
cat "$OUT/report.md"
echo "[demo] wrote $OUT/report.md, $MESH, pictures and JSON" >&2
