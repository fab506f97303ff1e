#!/usr/bin/env python3
"""Distributed rendering on this machine (docs/BENCHMARKS.md, "Distributed rendering"): one process with
2 threads against mpirun with 2 ranks x 1 thread and 3 ranks x 1 thread (rank 0 serves and renders on
its threads; 3 ranks oversubscribe the 2 cores), for an offline path-traced render and an IGI walk,
the configurations interleaved run by run; tiles per second, efficiency,
bytes per tile and per frame, the server's share of the time; walks at 640x480 and 1920x1080 (frame
time, bytes a pixel back, the apron); then a model of how the IGI frame rate scales to 16, 32 and 64
nodes at both sizes on a 10 Gbit network, from the measured tile CPU time, serial time, bytes and
server time.

Usage: python3 bench/bench_distributed.py [--runs 3] [--binary build/candela]
Runs in a scratch directory (bench-out/distributed); prints Markdown tables."""
import argparse, json, os, re, statistics, subprocess, sys

ap = argparse.ArgumentParser()
ap.add_argument("--runs", type=int, default=3)
ap.add_argument("--binary", default="build/candela")
ap.add_argument("--size-runs", type=int, default=1, help="runs of each walk at 640x480 and 1920x1080")
ap.add_argument("--model-only", action="store_true", help="only the model, from the last run's measurements")
ap.add_argument("--scene", help="the walks at 640x480 and 1920x1080 and the model on this scene's tour (default: the small building)")
ap.add_argument("--sizes-only", action="store_true", help="only the walks at 640x480 and 1920x1080 and the model")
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
# The walks without the temporal reuse (walk's default since issue 18), as measured before it: workers
# send final pixels (8 bytes) rather than the G-buffer the reuse's reprojection needs at the server
WALK = ["walk", scene, "--camera-path", "tour", "--frames", "0:60", "--resolution", "320x240", "--csv", "w.csv",
        "--reuse", "0"]

def med(v): return statistics.median(v)

DIST = re.compile(r"per frame ([\d.]+) KB to the workers, ([\d.]+) KB back \(([\d.]+) KB per tile, ([\d.]+) bytes a pixel "
                  r"of the workers' tiles; rank 0 rendered (\d+)% of the tiles\); server busy ([\d.]+)%")

def walk_record(out, rows):
    """A walk's medians over `rows` (CSV lines) and its distributed summary line."""
    col = lambda k: med([float(r.split(",")[k]) for r in rows])
    m = DIST.search(out)
    g = lambda k: float(m.group(k)) if m else 0.0
    return {"ms": col(2), "filter": col(6), "tiles_ms": col(16), "apron": col(18), "to": g(1), "back": g(2),
            "tile_kb": g(3), "bpp": g(4), "own": g(5), "busy": g(6)}

offline, walk = {}, {}
measured = os.path.join(OUT, "measured.json")
if args.model_only:
    offline, walk = json.load(open(measured))
for name, _, _ in CONFIGS:
    offline.setdefault(name, [])
    walk.setdefault(name, [])
for _ in range(0 if args.model_only or args.sizes_only else args.runs):
    for name, prefix, threads in CONFIGS:
        rs, ws = offline[name], walk[name]
        run(prefix + [BIN] + RENDER + ["--threads", str(threads)])
        rs.append(json.load(open(os.path.join(OUT, "r.json"))))
        out = run(prefix + [BIN] + WALK + ["--threads", str(threads)])
        rows = open(os.path.join(OUT, "w.csv")).read().strip().split("\n")[1:]
        ms = [float(r.split(",")[2]) for r in rows]
        ws.append(walk_record(out, rows[5:]))
if not args.model_only and not args.sizes_only:
    json.dump([offline, walk], open(measured, "w"))
if args.sizes_only:
    offline = {}

def tables_320():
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

if offline:
    tables_320()

# Frames at the sizes people walk at: one process x 2 threads and 3 ranks x 1 thread, then the model
SIZES = [("640x480", 640 * 480, "0:14"), ("1920x1080", 1920 * 1080, "0:8")]
sizes = {}
size_scene = os.path.abspath(args.scene) if args.scene else scene
sized = os.path.join(OUT, "sizes-%s.json" % os.path.splitext(os.path.basename(size_scene))[0])
if args.model_only and os.path.exists(sized):
    sizes = json.load(open(sized))
else:
    for label, _, frames in SIZES:
        for name, prefix, threads in (CONFIGS[0], CONFIGS[2]):
            for _ in range(args.size_runs):
                out = run(prefix + [BIN, "walk", size_scene, "--camera-path", "tour", "--frames", frames, "--resolution", label,
                                    "--csv", "s.csv", "--threads", str(threads), "--reuse", "0"])
                rows = open(os.path.join(OUT, "s.csv")).read().strip().split("\n")[1:]
                sizes.setdefault(label, {}).setdefault(name, []).append(walk_record(out, rows[3:]))
    json.dump(sizes, open(sized, "w"))

print("\n### IGI walk at 640x480 and 1920x1080: %s, tour (median of the frames after the first 3)\n" % os.path.basename(size_scene))
print("| size | configuration | frame ms | tiles ms | efficiency | bytes a pixel back (workers' tiles) | apron (shaded twice) | "
      "KB per frame to each worker (bytes a pixel) | server busy in the tile phase |")
print("|---|---|---|---|---|---|---|---|---|")
for label, pixels, _ in SIZES:
    one = sizes[label][CONFIGS[0][0]]
    for name in (CONFIGS[0][0], CONFIGS[2][0]):
        ws = sizes[label][name]
        ms = med([w["ms"] for w in ws])
        dist = name != CONFIGS[0][0]
        print(f"| {label} | {name} | {ms:.0f} | {med([w['tiles_ms'] for w in ws]):.0f} | {med([w['ms'] for w in one]) / ms:.2f} | "
              + (f"{med([w['bpp'] for w in ws]):.2f} | {100 * med([w['apron'] for w in ws]) / pixels:.1f}% | "
                 f"{med([w['to'] for w in ws]) / 2:.0f} ({1e3 * med([w['to'] for w in ws]) / 2 / pixels:.2f}) | "
                 f"{med([w['busy'] for w in ws]):.1f}% |" if dist else "- | - | - | - |"))

# The model: an IGI frame on N nodes of 8 cores (the server's node renders too) is every rank's serial
# part (VPLs, the estimate's merge and smoothing, the cache), then the tile phase: the tiles' CPU time
# (with their aprons) over 8N cores, bounded below by the final pixels into the server over its 10 Gbit
# link, the merged estimate out of it down a binomial tree (log2 N copies; the link is full duplex), and
# the server's own handling of the messages; plus a round trip of latency.
link = 10e9 / 8 / 1e3  # KB per second
import math
for label, pixels, _ in SIZES:
    one, three = sizes[label][CONFIGS[0][0]], sizes[label][CONFIGS[2][0]]
    tiles_cpu = 2 * med([w["tiles_ms"] for w in one])               # both threads busy in the tile phase
    serial = med([w["ms"] - w["tiles_ms"] for w in three])            # distributed: the filter is in the tiles
    apron = med([w["apron"] for w in three]) / pixels
    bpp = med([w["bpp"] for w in three])
    bcast_kb = med([w["to"] for w in three]) / 2                      # one worker's copy
    busy_ms = med([w["busy"] / 100 * w["tiles_ms"] for w in three])  # the server's thread collecting every tile (CPU time)
    print(f"\n### Model: IGI frames at {label} on N nodes of 8 cores, 10 Gbit into the server\n")
    print("| nodes | serial ms | tiles ms (compute) | pixels in ms | estimate out ms | server ms | frame ms | fps | bottleneck of the tile phase |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in (1, 4, 16, 32, 64):
        compute = tiles_cpu * (1 + (apron if n > 1 else 0)) / (8 * n)
        net_in = 1000 * pixels * bpp / 1e3 / link if n > 1 else 0.0
        net_out = 1000 * bcast_kb * math.ceil(math.log2(n)) / link if n > 1 else 0.0
        server = busy_ms if n > 1 else 0.0
        phase = max(compute, net_in, net_out, server)
        which = max((compute, "compute"), (net_in, "pixels in"), (net_out, "estimate out"), (server, "server"))[1]
        frame = serial + phase + (0.2 if n > 1 else 0)
        print(f"| {n} | {serial:.1f} | {compute:.1f} | {net_in:.1f} | {net_out:.1f} | {server:.1f} | {frame:.1f} | "
              f"{1000 / frame:.0f} | {which} |")
    print(f"\n(inputs at {label}: {tiles_cpu:.0f} ms of tile CPU per frame on this machine, apron {100 * apron:.1f}%, "
          f"{bpp:.2f} bytes a pixel back, {bcast_kb:.0f} KB of broadcasts per worker per frame, the server "
          f"{busy_ms:.1f} ms a frame handling messages, {serial:.1f} ms serial on every rank)")
