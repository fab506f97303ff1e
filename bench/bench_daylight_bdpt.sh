#!/usr/bin/env bash
# BDPT under daylight (docs/BENCHMARKS.md, "BDPT with lights at infinity"): the rooms of
# bench/bench_daylight.sh (run it first: it makes the scenes and the masters), 30 s each at 160x120,
# max depth 5, 3 seeds: BDPT with the light cache and the portals, BDPT with the light BVH without
# portals, and the path tracer with the cache and the portals in the same run; then the table of RMSE,
# noise-corrected RMSE, the worst pixel's share, spp, the image mean against the master's, and the
# path tracer's RMSE over each's.
#   bash bench/bench_daylight_bdpt.sh [OUT_DIR]      (default bench-out/daylight; about 9 minutes on 2 cores)
# Candela is ./build/candela, or $CANDELA.
set -euo pipefail
C=${CANDELA:-./build/candela}
C=$(realpath "$C")
OUT=${1:-bench-out/daylight}
cd "$OUT"
for f in east_portals.json east_noportals.json master.exr master_office.exr; do
  [ -f "$f" ] || { echo "bench_daylight_bdpt.sh: $OUT/$f is missing: run bench/bench_daylight.sh first" >&2; exit 2; }
done
R=160x120
run() {  # name scene integrator sampler camera seed
  "$C" render "$2" --camera "$5" --resolution $R --max-depth 5 --time 30 --seed "$6" --integrator "$3" \
    --light-sampler "$4" -o "b_$1_$5_$6.exr" --no-progress > "b_$1_$5_$6.log" 2>&1
  local ref=master.exr; [ "$5" = office ] && ref=master_office.exr
  "$C" compare "b_$1_$5_$6.exr" "$ref" > "bc_$1_$5_$6.txt"
}
for seed in 1 2 3; do
  for cam in east-office office; do
    run bdpt-cache-portals east_portals.json bdpt cache $cam $seed
    run bdpt-bvh-noportals east_noportals.json bdpt bvh $cam $seed
    run path-cache-portals east_portals.json path cache $cam $seed
  done
done
python3 - <<'PY'
import re, statistics
print("| camera | run | seeds | RMSE median (range) | noise-corrected | worst pixel share median (max) | spp | mean / master | path tracer (cache, portals) / this |")
print("|---|---|---|---|---|---|---|---|---|")
for cam in ["east-office", "office"]:
    rows = {}
    for name in ["path-cache-portals", "bdpt-cache-portals", "bdpt-bvh-noportals"]:
        rs = []
        for seed in [1, 2, 3]:
            lines = [l.split() for l in open(f"bc_{name}_{cam}_{seed}.txt")]
            d = {l[0]: l[1] for l in lines if len(l) >= 2}
            m = next(l for l in lines if l[0] == "mean")
            log = open(f"b_{name}_{cam}_{seed}.log").read()
            rs.append((float(d["rmse"]), float(d["rmse_corrected"]), float(d["worst_pixel_share"]),
                       int(re.search(r"(\d+) spp", log).group(1)), float(m[1]) / float(m[2])))
        rows[name] = rs
    p = statistics.median(x[0] for x in rows["path-cache-portals"])
    for name, rs in rows.items():
        r = sorted(x[0] for x in rs)
        print(f"| {cam} | {name} | {len(rs)} | {statistics.median(r):.4f} ({r[0]:.4f}-{r[-1]:.4f}) | "
              f"{statistics.median(x[1] for x in rs):.4f} | {100 * statistics.median(x[2] for x in rs):.1f}% ({100 * max(x[2] for x in rs):.1f}%) | "
              f"{int(statistics.median(x[3] for x in rs))} | {statistics.median(x[4] for x in rs):.4f} | {p / statistics.median(r):.2f} |")
PY
