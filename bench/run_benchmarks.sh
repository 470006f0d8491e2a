#!/usr/bin/env bash
# nefem — run the benchmarks and summarise them.
#
#   bench/run_benchmarks.sh BUILD_DIR OUT_DIR [extra Google Benchmark flags...]
#
# Runs BUILD_DIR/bin/bench_quadrature (JSON into OUT_DIR/bench_quadrature.json) and writes
# OUT_DIR/bench_quadrature.md: per model and order, the raw OpenCASCADE surface evaluation rate
# (S, S_u, S_v), the rule construction rates (boundary faces; curved and straight tets) and the
# ratio raw eval rate / rule point rate. The face-rule ratio is the issue's figure (goal <= 2).
# Rates are per CPU second (Google Benchmark's default), so a busy machine costs wall time more
# than accuracy. NEFEM_BENCH_REPETITIONS (default 3) repetitions, interleaved in random order;
# the table shows the medians.
set -euo pipefail

if [ $# -lt 2 ]; then
  echo "usage: $0 BUILD_DIR OUT_DIR [benchmark flags...]" >&2
  exit 2
fi
BUILD=$1
OUT=$2
shift 2
BIN="$BUILD/bin/bench_quadrature"
if [ ! -x "$BIN" ]; then
  echo "$0: $BIN not built (it needs Google Benchmark: libbenchmark-dev; then rebuild)" >&2
  exit 1
fi
REPS=${NEFEM_BENCH_REPETITIONS:-3}
mkdir -p "$OUT"
JSON="$OUT/bench_quadrature.json"
MD="$OUT/bench_quadrature.md"

echo "[bench] $BIN -> $JSON ($REPS repetitions)" >&2
REP_FLAGS=()
if [ "$REPS" -gt 1 ]; then
  # Repetitions interleaved in random order: a burst of load on a shared machine then hits the
  # raw evaluation and the rules alike, instead of skewing the ratio of two runs taken apart.
  REP_FLAGS=(--benchmark_repetitions="$REPS" --benchmark_report_aggregates_only=true
    --benchmark_enable_random_interleaving=true)
fi
"$BIN" --benchmark_format=json "${REP_FLAGS[@]}" "$@" >"$JSON.tmp"
mv "$JSON.tmp" "$JSON"

# ---- JSON -> markdown ---------------------------------------------------------------------------
if command -v python3 >/dev/null 2>&1 && python3 -c 'import json' >/dev/null 2>&1; then
  python3 - "$JSON" "$MD" <<'PY'
import json, sys

src, dst = sys.argv[1], sys.argv[2]
with open(src) as f:
    data = json.load(f)

# (model, kind, q) -> entry; kind in raw, face, curved, straight. Medians when repeated.
rows, models = {}, []
for b in data.get("benchmarks", []):
    rt, agg = b.get("run_type", "iteration"), b.get("aggregate_name", "")
    if rt == "aggregate" and agg != "median":
        continue
    parts = b.get("run_name", b["name"]).split("/")
    fam, model = parts[0], parts[1]
    q = next((int(p[2:]) for p in parts if p.startswith("q:")), None)
    kind = {"BM_RawSurfaceEval": "raw", "BM_FaceRules": "face"}.get(fam)
    if fam == "BM_ElementRules":
        kind = parts[2]
    if kind is None or q is None:
        continue
    key = (model, kind, q)
    if rt == "iteration" and key in rows and rows[key].get("run_type") == "aggregate":
        continue
    if rt == "aggregate" or key not in rows:
        rows[key] = b
    if model not in models:
        models.append(model)

def rate(model, kind, q):
    b = rows.get((model, kind, q))
    return None if b is None else b.get("items_per_second")

def m(x):
    return "—" if not x else f"{x / 1e6:.2f}"  # None or 0: no rule of that kind was timed

def ratio(a, b):
    return "—" if a is None or not b else f"{a / b:.2f}"

ctx = data.get("context", {})
out = ["# Quadrature rule construction vs raw surface evaluation", ""]
out.append(f"{ctx.get('date', '')}, {ctx.get('num_cpus', '?')} CPUs at {ctx.get('mhz_per_cpu', '?')} MHz, "
           f"load average {', '.join(f'{x:.2f}' for x in ctx.get('load_avg', []))}; "
           f"rates per CPU second, median of repetitions where repeated.")
out.append("")
out.append("- raw eval: `FaceGeometry::eval` (S, S_u, S_v; OpenCASCADE `Geom_Surface::D1`) at the (u,v) of "
           "every boundary cell's quadrature points of order q, in M evaluations/s;")
out.append("- face rules: every boundary face's rule (union of `surface_rule` over its cells, uncached), "
           "M points/s;")
out.append("- curved / straight tets: `compute_element_rule` (uncached) for every valid curved / straight tet, "
           "M points/s (a cone base evaluation gives ceil((q+1)/2) points, so curved tets can beat raw eval);")
out.append("- ratio = raw eval rate / rule point rate. **raw / face is the issue's figure: goal <= 2.**")
out.append("")

worst = None
for model in models:
    any_row = next((rows[k] for k in rows if k[0] == model), {})
    out.append(f"## {model}")
    out.append("")
    out.append(f"{int(any_row.get('boundary_faces', 0))} boundary faces, {int(any_row.get('cells', 0))} cells; "
               f"{int(any_row.get('curved_tets', 0))} curved and {int(any_row.get('straight_tets', 0))} straight tets "
               f"({int(any_row.get('invalid_tets', 0))} invalid, skipped).")
    out.append("")
    out.append("| q | raw eval (M/s) | face rules (M pts/s) | **raw / face** | curved tets (M pts/s) | raw / curved "
               "| straight tets (M pts/s) | raw / straight |")
    out.append("|---:|---:|---:|---:|---:|---:|---:|---:|")
    qs = sorted({k[2] for k in rows if k[0] == model})
    for q in qs:
        raw, face = rate(model, "raw", q), rate(model, "face", q)
        cur, st = rate(model, "curved", q), rate(model, "straight", q)
        if raw is not None and face:
            r = raw / face
            if worst is None or r > worst[0]:
                worst = (r, model, q)
        out.append(f"| {q} | {m(raw)} | {m(face)} | **{ratio(raw, face)}** | {m(cur)} | {ratio(raw, cur)} "
                   f"| {m(st)} | {ratio(raw, st)} |")
    out.append("")

if worst:
    verdict = "within" if worst[0] <= 2 else "ABOVE"
    out.append(f"Worst raw / face ratio: **{worst[0]:.2f}** ({worst[1]}, q = {worst[2]}): {verdict} the goal of 2.")
    out.append("")
with open(dst, "w") as f:
    f.write("\n".join(out))
PY
else
  # Fallback: Google Benchmark writes one JSON field per line, which awk can follow.
  awk '
    function num(s) { sub(/^[^:]*:[ ]*/, "", s); sub(/,[ ]*$/, "", s); return s + 0 }
    function str(s) { sub(/^[^:]*:[ ]*"/, "", s); sub(/",?[ ]*$/, "", s); return s }
    function flush(   n, p, i, model, kind, q, key) {
      if (run == "") return
      if (rtype == "aggregate" && agg != "median") { run = ""; return }
      n = split(run, p, "/"); model = p[2]; kind = ""; q = ""
      if (p[1] == "BM_RawSurfaceEval") kind = "raw"
      else if (p[1] == "BM_FaceRules") kind = "face"
      else if (p[1] == "BM_ElementRules") kind = p[3]
      for (i = 1; i <= n; i++) if (p[i] ~ /^q:/) q = substr(p[i], 3) + 0
      if (kind != "" && q != "") {
        key = model SUBSEP kind SUBSEP q
        if (!(key in rate) || rtype == "aggregate") rate[key] = ips
        if (!(model in seen)) { seen[model] = 1; order[++nm] = model }
        if (!((model SUBSEP q) in hasq)) { hasq[model SUBSEP q] = 1; qs[model] = qs[model] " " q }
        info[model] = faces " boundary faces, " cells " cells; " ctets " curved and " stets " straight tets (" itets " invalid, skipped)."
      }
      run = ""
    }
    /"run_name":/       { run = str($0) }
    /"run_type":/       { rtype = str($0) }
    /"aggregate_name":/ { agg = str($0) }
    /"items_per_second":/ { ips = num($0) }
    /"boundary_faces":/ { faces = num($0) }
    /"cells":/          { cells = num($0) }
    /"curved_tets":/    { ctets = num($0) }
    /"straight_tets":/  { stets = num($0) }
    /"invalid_tets":/   { itets = num($0) }
    /^[ ]*}/            { flush(); agg = ""; rtype = "iteration" }
    function m(x) { return x == "" ? "—" : sprintf("%.2f", x / 1e6) }
    function r(a, b) { return (a == "" || b == "" || b == 0) ? "—" : sprintf("%.2f", a / b) }
    END {
      print "# Quadrature rule construction vs raw surface evaluation\n"
      print "Rates per CPU second (M/s); ratio = raw eval rate / rule point rate. **raw / face is the issue figure: goal <= 2.**\n"
      worst = -1
      for (k = 1; k <= nm; k++) {
        model = order[k]
        print "## " model "\n"
        print info[model] "\n"
        print "| q | raw eval (M/s) | face rules (M pts/s) | **raw / face** | curved tets (M pts/s) | raw / curved | straight tets (M pts/s) | raw / straight |"
        print "|---:|---:|---:|---:|---:|---:|---:|---:|"
        nq = split(qs[model], ql, " ")
        # qs are registered in increasing order
        for (j = 1; j <= nq; j++) {
          q = ql[j]
          raw = ((model SUBSEP "raw" SUBSEP q) in rate) ? rate[model, "raw", q] : ""
          face = ((model SUBSEP "face" SUBSEP q) in rate) ? rate[model, "face", q] : ""
          cur = ((model SUBSEP "curved" SUBSEP q) in rate) ? rate[model, "curved", q] : ""
          st = ((model SUBSEP "straight" SUBSEP q) in rate) ? rate[model, "straight", q] : ""
          if (raw != "" && face != "" && face > 0 && raw / face > worst) { worst = raw / face; wm = model; wq = q }
          printf "| %s | %s | %s | **%s** | %s | %s | %s | %s |\n", q, m(raw), m(face), r(raw, face), m(cur), r(raw, cur), m(st), r(raw, st)
        }
        print ""
      }
      if (worst >= 0) printf "Worst raw / face ratio: **%.2f** (%s, q = %s): %s the goal of 2.\n", worst, wm, wq, (worst <= 2 ? "within" : "ABOVE")
    }
  ' "$JSON" >"$MD"
fi
echo "[bench] summary: $MD" >&2
cat "$MD"
