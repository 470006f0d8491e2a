#!/usr/bin/env bash
# ./run demo: the built-in plate-cylinders model in a farfield box, meshed, verified and drawn,
# and a small Poisson convergence study on the sphere with its plot. Writes under results/: the
# mesh (.nefem.h5 + .xdmf for ParaView), PNG pictures (VTK; a private Xvfb is started when there
# is no X display), JSON outputs and REPORT.md, which shows them.
set -euo pipefail
NEFEM=$1
OUT=$2
mkdir -p "$OUT"
MODEL=builtin:plate-cylinders
MESH="$OUT/plate-cylinders.nefem.h5"
echo "[demo] 1/6 B-rep summary of $MODEL (the paper's Table 1)" >&2
"$NEFEM" info "$MODEL" --json > "$OUT/info.json"
echo "[demo] 2/6 mesh the flow domain in a farfield box (K = 10), h = 0.4 on the body" >&2
"$NEFEM" mesh "$MODEL" --method nefem --farfield box:10 --size 0.4 --baseline --order 4 -o "$MESH" --json > "$OUT/mesh.json"
echo "[demo] 3/6 verify: volume, area, flux, Jacobians, conformity" >&2
"$NEFEM" verify "$MESH" --json > "$OUT/verify.json"
echo "[demo] 4/6 pictures (VTK)" >&2
for view in surface clip layer compare; do
  "$NEFEM" render "$MESH" --view $view -o "$OUT/$view.png" --json --quiet > "$OUT/render-$view.json"
done
echo "[demo] 5/6 convergence study of Poisson on the sphere, with its plot" >&2
STUDY="builtin:sphere --problem poisson --degrees 1,2 --sizes 0.6,0.45,0.35"
"$NEFEM" study $STUDY --plot "$OUT/convergence.png" --quiet > "$OUT/study.txt"
echo "[demo] 6/6 report" >&2
{
  echo "# nefem demo: plate-cylinders in a farfield box"
  echo
  echo "Commands (from the project root, after ./run build):"
  echo
  echo '```'
  echo "build/bin/nefem info $MODEL"
  echo "build/bin/nefem mesh $MODEL --method nefem --farfield box:10 --size 0.4 --baseline --order 4 -o $MESH"
  echo "build/bin/nefem verify $MESH"
  echo "build/bin/nefem render $MESH --view surface|clip|layer|compare -o F.png"
  echo "build/bin/nefem study $STUDY --plot $OUT/convergence.png"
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
  echo
  echo "## Pictures"
  echo
  echo "All drawn by VTK with one fixed isometric camera fitted to the body (the farfield's outer faces"
  echo "are left out)."
  echo
  echo "### Surface mesh (cf. the paper's Figures 13 and 19)"
  echo "Boundary triangles by CAD face (traversing against ordinary once the mesh has traversing faces),"
  echo "CAD curves in black, GS-points in red."
  echo
  echo "![surface mesh](surface.png)"
  echo
  echo "### Gmsh's standard FEM surface mesh next to nefem's, same B-rep and spacing"
  echo "Triangle counts and min normalised edges are in the panel titles and render-compare.json."
  echo
  echo "![Gmsh and nefem surface meshes](compare.png)"
  echo
  echo "### Volume mesh clipped at the body's mid-plane (cf. Figure 16)"
  echo "Straight tets grey; curved tets orange (cones from one face) and red (split tets)."
  echo
  echo "![clipped volume mesh](clip.png)"
  echo
  echo "### The NEFEM layer: curved tets in green over the surface mesh"
  echo
  echo "![layer](layer.png)"
  echo
  echo "## Convergence: Poisson on the sphere"
  echo "L2 error against h_eff = (volume / tets)^(1/3), one colour per degree p; NEFEM solid, the"
  echo "isoparametric baselines dashed."
  echo
  echo '```'
  cat "$OUT/study.txt"
  echo '```'
  echo
  echo "![convergence plot](convergence.png)"
  echo
  echo "This mesh is nefem's (--method nefem): the NEFEM remesher's traversing elements, a layer of"
  echo "tets grown from them, TetGen inside. Its figures against Gmsh's standard volume mesh of the"
  echo "same CAD and spacing (--baseline):"
  echo
  python3 - "$OUT/mesh.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
v, b = j["volume"], j["baseline"]
print("| | tets | min normalised edge |")
print("|---|---|---|")
print(f"| Gmsh standard | {b['tets']} | {b['min_normalized_edge']:.4f} |")
print(f"| nefem | {v['tets']} ({v['layer_tets']} layer, {v['curved_tets']} curved) | {v['min_normalized_edge']:.4f} (x{j['increase_factor']:.2f}) |")
PY
} > "$OUT/REPORT.md.tmp"
mv "$OUT/REPORT.md.tmp" "$OUT/REPORT.md"
rm -f "$OUT/report.md" "$OUT/curved.png"  # the names of earlier demos
cat "$OUT/REPORT.md"
echo "[demo] wrote $OUT/REPORT.md, $MESH, pictures and JSON" >&2
