# The scratch folder and the models of the surface tables (scripts/surface_table.sh, scripts/slide_table.sh): MODEL H
# [more options]; H ending in .json is a spacing file (--spacing H).
# shellcheck disable=SC2034
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
rows=(
  "builtin:plate-cylinders 0.4"
  "builtin:plate-cylinders 0.2"
  "builtin:plate-cylinders 0.4 --farfield box:10"
  "builtin:torus 0.3"
  "tests/data/cad/screw.step 3"
  "tests/data/cad/t20_part.step 5"
  "tests/data/cad/plate_six_holes.stp 20"
  "tests/data/cad/onera_m6_blunt_te.igs 60"
  "tests/data/cad/onera_m6_blunt_te.igs 30"
  "tests/data/cad/crank_arm.brep 4"
  "tests/data/cad/pump_nut.brep 8"
  "tests/data/cad/pump_nut.brep 4"
  "tests/data/shapes/step.brep 0.3"
  "tests/data/shapes/u_channel.brep 0.3"
  "tests/data/shapes/plate_hole.brep 0.3"
  "tests/data/shapes/corner_chamfer.brep 0.3"
  "builtin:blunt-wing 100"
  "builtin:blunt-wing examples/spacing/blunt_wing.json"
  "builtin:blunt-wing examples/spacing/blunt_wing.json --farfield box:5"
)

# Splits a row into $model, $size, $rest and the spacing option ${sizearg[@]}: --size H, or
# --spacing FILE when H ends in .json.
parse_row() {
  read -r model size rest <<<"$1"
  sizearg=(--size "$size")
  [[ $size == *.json ]] && sizearg=(--spacing "$size")
  return 0
}
