#!/usr/bin/env bash
# `nefem info --json` on every shared CAD file and built-in, as a markdown table against the
# reference figures of tests/data/cad/README.md (docs/RESULTS.md, issue 2).
set -euo pipefail
NEFEM=${1:-build/bin/nefem}
CAD=$(dirname "$0")/../tests/data/cad
echo "| model | faces | surfaces | curves | min curve | max curve | volume | area | closed | max edge gap |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for m in builtin:plate-cylinders builtin:blunt-wing builtin:sphere builtin:torus builtin:cylinder "$CAD"/*.brep "$CAD"/*.step "$CAD"/*.stp "$CAD"/*.igs; do
  "$NEFEM" info "$m" --json | python3 -c '
import json, sys
d = json.load(sys.stdin)
name = d["model"].split("/")[-1]
row = [name, d["faces"], d["surfaces"], d["curves"], "%.10g" % d["min_curve_length"], "%.10g" % d["max_curve_length"],
       "%.15g" % d["volume"], "%.15g" % d["area"], d["closed"], "%.2g" % d["max_edge_gap"]]
print("| " + " | ".join(str(x) for x in row) + " |")'
done
