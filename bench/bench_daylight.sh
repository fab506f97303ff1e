#!/usr/bin/env bash
# Daylight through the windows (docs/BENCHMARKS.md, "Daylight through the windows"): a generated
# building with outer windows and every room's lamps off, two rooms seen from inside (the sunlit
# `east-office`, a camera this script adds, and the north-facing `office`), rendered for 30 s each
# without and with the windows' portals, by the light BVH and the light cache, over 3 seeds, against
# masters (cache + portals, seed 1000); then the table of RMSE, noise-corrected RMSE, the worst pixel's
# share, spp and the share of shadow rays that reached their light.
#   bash bench/bench_daylight.sh [OUT_DIR]      (default bench-out/daylight; about 30 minutes on 2 cores)
# Candela is ./build/candela, or $CANDELA.
set -euo pipefail
C=${CANDELA:-./build/candela}
C=$(realpath "$C")
OUT=${1:-bench-out/daylight}
mkdir -p "$OUT"
cd "$OUT"
R=160x120
"$C" generate building --preset small --daylight --lights-off 1 -o dark_day.json > generate.log
python3 - <<'PY'
import json
j = json.load(open("dark_day.json"))
j["cameras"] = [{"name": "east-office", "eye": [12.6, 1.5, 4.7], "target": [16.5, 0.9, 2.4], "fov": 60}]
del j["camera_paths"]
json.dump(j, open("east_portals.json", "w"), indent=1)
del j["portals"]
json.dump(j, open("east_noportals.json", "w"), indent=1)
PY
[ -f master.exr ] || "$C" master east_portals.json --camera east-office --resolution $R --spp 16384 --seed 1000 -o master.exr -y --no-progress > master.log
[ -f master_office.exr ] || "$C" master east_portals.json --camera office --resolution $R --spp 8192 --seed 1000 -o master_office.exr -y --no-progress > master_office.log
for seed in 1 2 3; do
  for cam in east-office office; do
    ref=master.exr; [ $cam = office ] && ref=master_office.exr
    for v in noportals portals; do
      for ls in bvh cache; do
        "$C" render east_$v.json --camera $cam --resolution $R --max-depth 5 --time 30 --seed $seed \
          --light-sampler $ls -o r_${cam}_${v}_${ls}_$seed.exr --no-progress > r_${cam}_${v}_${ls}_$seed.log 2>&1
        "$C" compare r_${cam}_${v}_${ls}_$seed.exr $ref > c_${cam}_${v}_${ls}_$seed.txt
      done
    done
  done
done
python3 - <<'PY'
import re, statistics, os
print("| camera | portals | sampler | seeds | RMSE median (range) | noise-corrected | worst pixel share median (max) | spp | reached | bvh without portals / this |")
print("|---|---|---|---|---|---|---|---|---|---|")
for cam in ["east-office", "office"]:
    rows = {}
    for v in ["noportals", "portals"]:
        for ls in ["bvh", "cache"]:
            rs = []
            for seed in [1, 2, 3]:
                d = dict(l.split()[:2] for l in open(f"c_{cam}_{v}_{ls}_{seed}.txt") if len(l.split()) >= 2)
                log = open(f"r_{cam}_{v}_{ls}_{seed}.log").read()
                rs.append((float(d["rmse"]), float(d["rmse_corrected"]), float(d["worst_pixel_share"]),
                           int(re.search(r"(\d+) spp", log).group(1)), float(re.search(r"([\d.]+)% reached", log).group(1))))
            rows[(v, ls)] = rs
    b = statistics.median(x[0] for x in rows[("noportals", "bvh")])
    for (v, ls), rs in rows.items():
        r = sorted(x[0] for x in rs)
        print(f"| {cam} | {'with' if v == 'portals' else 'without'} | {ls} | {len(rs)} | {statistics.median(r):.4f} ({r[0]:.4f}-{r[-1]:.4f}) | "
              f"{statistics.median(x[1] for x in rs):.4f} | {100 * statistics.median(x[2] for x in rs):.1f}% ({100 * max(x[2] for x in rs):.1f}%) | "
              f"{int(statistics.median(x[3] for x in rs))} | {statistics.median(x[4] for x in rs):.1f}% | {b / statistics.median(r):.2f} |")
PY
