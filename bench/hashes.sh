#!/usr/bin/env bash
# Hashes the outputs of a fixed list of renders, walks, generated scenes, exports and distributed runs,
# so that a change meant to keep behaviour (a refactor) can be shown to leave every image and file
# bit-identical:
#
#   bash bench/hashes.sh OLD_BUILD_DIR /tmp/old > old.txt
#   bash bench/hashes.sh build /tmp/new > new.txt && diff old.txt new.txt
#
# Everything runs at fixed sample counts (no time limits), so the outputs are a pure function of the
# binary. Walk CSVs are hashed without their timing columns. Takes about 5 minutes on 2 cores.
set -euo pipefail
BUILD=$(realpath "${1:?usage: hashes.sh BUILD_DIR OUT_DIR}")
OUT=${2:?usage: hashes.sh BUILD_DIR OUT_DIR}
BIN="$BUILD/candela"
rm -rf "$OUT"
mkdir -p "$OUT"
cd "$OUT"
run() { "$BIN" "$@" > /dev/null 2> /dev/null || { echo "failed: candela $*" >&2; exit 1; }; }
MPI=(mpirun -n 3 --bind-to none --oversubscribe)
[ "$(id -u)" = 0 ] && MPI+=(--allow-run-as-root)

# Generated scenes (layout, furnishing, lights, cameras and paths).
for p in small erw10 ellipse conference; do run generate building --preset "$p" -o "gen-$p.json"; done
run generate building --preset small --seed 7 --storeys 3 --wings 2 --lights-off 0.5 -o gen-small7.json
S=gen-small.json
Q=(--resolution 96x72 --spp 4)

# Offline renders: every integrator, light sampler and mode at a few samples.
for ls in uniform power bvh importance importance-bvh cache; do
  run render builtin:default "${Q[@]}" --light-sampler "$ls" -o "default-$ls.exr"
  run render "$S" --camera office "${Q[@]}" --light-sampler "$ls" -o "small-$ls.exr"
done
run render builtin:default "${Q[@]}" --importance-mode threshold --light-sampler importance -o default-threshold.exr
run render "$S" --camera corridor "${Q[@]}" --max-depth 1 -o small-d1.exr
run render "$S" --camera corridor "${Q[@]}" --max-depth 0 -o small-d0.exr
run render "$S" --camera office "${Q[@]}" --packet 8 --tile-size 16 --threads 1 -o small-packet8.exr
run render "$S" --camera office --resolution 96x72 --spp 40 --guide -o small-guide.exr
run render "$S" --camera office "${Q[@]}" --integrator bdpt -o small-bdpt.exr
run render builtin:default "${Q[@]}" --integrator bdpt --light-sampler bvh -o default-bdpt.exr
run render builtin:furnace --resolution 32x32 --spp 8 -o furnace.exr
run render "$S" --camera office --resolution 96x72 --integrator igi -o small-igi.exr
run render "$S" --camera office --resolution 96x72 --integrator igi --vpl-pdf power --no-filter -o small-igi-power.exr
run render "$S" --camera-path tour --path-frame 120 "${Q[@]}" -o small-tour120.exr
run render "$S" --camera office "${Q[@]}" --importance-out est.json --light-sampler importance -o small-est.exr
run render "$S" --camera office "${Q[@]}" --importance-in est.json --light-sampler importance-bvh -o small-est-in.exr
# Checkpoint and resume: 4 spp saved, resumed to 8.
run render "$S" --camera office --resolution 96x72 --spp 4 --checkpoint run.ckpt --checkpoint-every 0 -o ck4.exr
run render "$S" --camera office --resolution 96x72 --spp 8 --resume run.ckpt -o ck8.exr
rm -f run.ckpt

# A view file as the viewer writes it (pose, settings, edits), rendered headless.
"$BIN" info "$S" > info-small.txt
cat > view.json <<EOF
{"format": "candela-view-1", "scene": "$S",
 "pose": {"eye": [2.0, 1.6, 2.0], "target": [6.0, 1.2, 3.0], "up": [0, 1, 0], "vfov": 55},
 "resolution": [96, 72], "integrator": "igi", "light_sampler": "cache", "spp": 1, "seed": 3, "max_depth": 5,
 "exposure": 0, "igi": {"vpl_paths": 24, "vpl_pdf": "importance", "interleave": 3, "filter": true,
   "clamp_distance": 0.1, "estimate_fraction": 0, "estimate_paths": 2048, "estimate_cache": true, "alpha": 0.2,
   "estimate_floor": 0.1, "vpl_temper": 0.5, "vpl_threshold": 0.001, "vpl_floor": 0.02, "vpl_counts": "dither",
   "vpl_whole": 0.01, "vpl_hold": 0.25, "fast_attack": true, "still_average": true, "reuse": false,
   "reuse_frames": 8, "clusters": 0, "warmup": 4},
 "lights_off": [0, 2], "material_colors": []}
EOF
run render --view view.json -o view.exr

# Walks: default, power (2002), reuse, refine at a still camera, edits.
W=(--resolution 96x72)
cat > edits.json <<'EOF'
[{"frame": 2, "light": 0, "on": false}, {"frame": 4, "light": 0, "on": true}]
EOF
walk() { local name=$1; shift; run walk "$S" "${W[@]}" -o "$name/%04d.exr" --csv "$name.csv" "$@"; }
walk tour --camera-path tour --frames 0:12
walk tour-power --camera-path tour --frames 0:6 --vpl-pdf power
walk tour-reuse --camera-path tour --frames 0:8 --reuse 1
walk still-refine --camera office --frames 0:8 --refine
walk rooms-edits --camera-path rooms --frames 0:6 --edits edits.json
walk clusters --camera-path corridor-walk --frames 0:6 --vpl-clusters 8

# Distributed: a render and a walk on 3 ranks.
if command -v mpirun > /dev/null; then
  "${MPI[@]}" "$BIN" render "$S" --camera office "${Q[@]}" --threads 1 -o mpi-render.exr > /dev/null 2>&1
  "${MPI[@]}" "$BIN" walk "$S" "${W[@]}" --camera-path tour --frames 0:6 --threads 1 -o mpi-walk/%04d.exr \
    --csv mpi-walk.csv > /dev/null 2>&1
fi

# Export.
mkdir -p pbrt && run export pbrt "$S" --camera office -o pbrt/small.pbrt

# Timing columns vary from run to run: keep the counts only.
for c in *.csv; do
  python3 - "$c" <<'PY'
import csv, sys
rows = list(csv.reader(open(sys.argv[1])))
keep = [i for i, h in enumerate(rows[0]) if not any(w in h for w in ("ms_", "_ms", "time", "fps", "seconds"))]
open(sys.argv[1] + ".counts", "w").write("\n".join(",".join(r[i] for i in keep) for r in rows) + "\n")
PY
  rm "$c"
done
sed -i '/seconds\|time\|built in/d' info-small.txt
find . -type f ! -name '*.json.tmp' | sort | xargs sha256sum
