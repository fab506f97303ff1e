#!/usr/bin/env python3
"""Distributed rendering on this machine (docs/BENCHMARKS.md, "Distributed rendering"): one process with
2 threads against mpirun with 2 ranks x 1 thread and 3 ranks x 1 thread (rank 0 serves and renders on
its threads; 3 ranks oversubscribe the 2 cores), for an offline path-traced render and an IGI walk,
the configurations interleaved run by run; tiles per second, efficiency,
bytes per tile and per frame, the server's share of the time; then a model of how the IGI frame rate
scales to 16 and 64 nodes on a 10 Gbit network, from the measured per-tile costs and message sizes.

Usage: python3 bench/bench_distributed.py [--runs 3] [--binary build/candela]
Runs in a scratch directory (bench-out/distributed); prints Markdown tables."""
import argparse, json, os, re, statistics, subprocess, sys

ap = argparse.ArgumentParser()
ap.add_argument("--runs", type=int, default=3)
ap.add_argument("--binary", default="build/candela")
ap.add_argument("--model-only", action="store_true", help="only the model, from the last run's measurements")
args = ap.parse_args()
BIN = os.path.abspath(args.binary)
OUT = os.path.abspath("bench-out/distributed")
os.makedirs(OUT, exist_ok=True)
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
MPI = ["mpirun", "--oversubscribe", "--bind-to", "none", "--mca", "btl_vader_single_copy_mechanism", "none"]

def run(cmd):
    r = subprocess.run(cmd, cwd=OUT, env=ENV, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr}")
    return r.stdout

scene = os.path.join(OUT, "building.json")
if not os.path.exists(scene):
    run([BIN, "generate", "building", "--preset", "small", "-o", scene])

CONFIGS = [("1 process x 2 threads", [], 2), ("2 ranks x 1 thread", MPI + ["-n", "2"], 1),
           ("3 ranks x 1 thread", MPI + ["-n", "3"], 1)]
RENDER = ["render", scene, "--camera", "office", "--resolution", "320x240", "--spp", "32", "--no-progress",
          "-o", "r.exr", "--stats", "r.json"]
WALK = ["walk", scene, "--camera-path", "tour", "--frames", "0:60", "--resolution", "320x240", "--csv", "w.csv"]

def med(v): return statistics.median(v)

offline, walk = {}, {}
measured = os.path.join(OUT, "measured.json")
if args.model_only:
    offline, walk = json.load(open(measured))
for name, _, _ in CONFIGS:
    offline.setdefault(name, [])
    walk.setdefault(name, [])
for _ in range(0 if args.model_only else args.runs):
    for name, prefix, threads in CONFIGS:
        rs, ws = offline[name], walk[name]
        run(prefix + [BIN] + RENDER + ["--threads", str(threads)])
        rs.append(json.load(open(os.path.join(OUT, "r.json"))))
        out = run(prefix + [BIN] + WALK + ["--threads", str(threads)])
        rows = open(os.path.join(OUT, "w.csv")).read().strip().split("\n")[1:]
        ms = [float(r.split(",")[2]) for r in rows]
        m = re.search(r"per frame ([\d.]+) KB to the workers, ([\d.]+) KB back \(([\d.]+) KB per tile\); server busy ([\d.]+)%", out)
        ws.append({"ms": med(ms[5:]), "filter": med([float(r.split(",")[6]) for r in rows[5:]]),
                   "to": float(m.group(1)) if m else 0, "back": float(m.group(2)) if m else 0,
                   "tile_kb": float(m.group(3)) if m else 0, "busy": float(m.group(4)) if m else 0})
if not args.model_only:
    json.dump([offline, walk], open(measured, "w"))

base = med([r["wall_seconds"]["render"] for r in offline[CONFIGS[0][0]]])
print("### Offline: path tracer, small building, office, 320x240, 32 spp (median of %d runs)\n" % args.runs)
print("| configuration | render s | tiles/s | efficiency | bytes per tile (both ways) | server busy |")
print("|---|---|---|---|---|---|")
tiles_total = None
for name, _, _ in CONFIGS:
    rs = offline[name]
    sec = med([r["wall_seconds"]["render"] for r in rs])
    d = rs[0].get("distributed", {})
    passes = rs[0]["passes"]
    tiles = d.get("tiles") or (passes + 1) * 80  # the estimation pass and every pass: 80 tiles of 32x32
    tiles_total = tiles
    print(f"| {name} | {sec:.2f} | {tiles / sec:.0f} | {base / sec:.2f} | "
          f"{(d.get('bytes_per_tile', 0) / 1e3):.1f} KB | {100 * med([r.get('distributed', {}).get('server_busy_share', 0) for r in rs]):.1f}% |")

wbase = med([w["ms"] for w in walk[CONFIGS[0][0]]])
print("\n### IGI walk: small building, tour, frames 5-59 of 0:60, 320x240 (median of %d runs)\n" % args.runs)
print("| configuration | frame ms | fps | efficiency | KB per frame to workers / back | KB per tile | server busy in the tile phase |")
print("|---|---|---|---|---|---|---|")
for name, _, _ in CONFIGS:
    ws = walk[name]
    ms = med([w["ms"] for w in ws])
    print(f"| {name} | {ms:.1f} | {1000 / ms:.1f} | {wbase / ms:.2f} | {med([w['to'] for w in ws]):.0f} / "
          f"{med([w['back'] for w in ws]):.0f} | {med([w['tile_kb'] for w in ws]):.1f} | {med([w['busy'] for w in ws]):.1f}% |")

# The model: an IGI frame = tiles rendered by N nodes x 8 cores, results into the server over one
# 10 Gbit link, the server's filter and merge, the merged estimate broadcast down a binomial tree (the
# server's link carries log2 copies), and a few round trips of latency.
w3 = walk[CONFIGS[2][0]]
cpu_ms = 2 * wbase                        # the frame's CPU time on this machine (2 threads)
back_kb = med([w["back"] for w in w3])
bcast_kb = med([w["to"] for w in w3]) / 2  # one worker's copy of the per-frame broadcasts
filter_ms = med([w["filter"] for w in walk[CONFIGS[0][0]]])
busy = med([w["busy"] for w in w3]) / 100
link = 10e9 / 8 / 1e3                     # KB per second
import math
for scale, label in ((1, "320x240"), (4, "640x480")):
    server_ms = scale * filter_ms + busy * wbase * scale  # the filter, plus the measured message handling
    print(f"\n### Model: IGI frames at {label} on N nodes of 8 cores, 10 Gbit into the server\n")
    print("| nodes | compute ms | network ms (into and out of the server) | server ms | frame ms | fps | bottleneck |")
    print("|---|---|---|---|---|---|---|")
    for n in (1, 4, 16, 64):
        compute = scale * cpu_ms / (8 * n)
        net = 1000 * (scale * back_kb + bcast_kb * math.ceil(math.log2(n + 1))) / link
        frame = max(compute, net, server_ms) + 0.2  # + latency: a broadcast and a round trip per frame
        which = max((compute, "compute"), (net, "network"), (server_ms, "server"))[1]
        print(f"| {n} | {compute:.1f} | {net:.1f} | {server_ms:.1f} | {frame:.1f} | {1000 / frame:.0f} | {which} |")
print(f"\n(inputs, 320x240: {cpu_ms:.0f} ms of CPU per frame, {back_kb:.0f} KB of tiles back per frame, "
      f"{bcast_kb:.0f} KB of broadcasts per worker per frame, filter {filter_ms:.1f} ms on the server, "
      f"server busy {100 * busy:.1f}% of the tile phase; 640x480 scales pixels by 4)")
