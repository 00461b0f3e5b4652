#!/usr/bin/env python3
"""Gloam's rasterizer against Mesa llvmpipe on performance.md section 2's workload.

Runs gloam_bench_frame and gl_peer back to back, alternating, for each scene, so both see the same
machine load (these machines vary 20-100 % from minute to minute: only ratios taken in the same
run mean anything). Prints a table of best / median frame times, speedups and checksum agreement,
then `min speedup vs llvmpipe: X` (the smaller of best and median speedups over all scenes).

Both programs print one JSON line:
  {"renderer":..., "scene":..., "width":..., "height":..., "threads":..., "best_ms":...,
   "median_ms":..., "covered":..., "passed_fragments":..., "sum_normal_z":...}

Python 3 standard library only. Exit status: 0, or 1 when a run failed or a checksum disagrees.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

DEFAULT_SCENES = ["quads:1", "mesh:100000", "mesh:1000000", "soup:100000:32", "quadsb:10"]

# performance.md: glibc's malloc trimming made llvmpipe 4x slower in this VM; both programs run
# with the same settings so neither is penalised. The shader cache is off so llvmpipe compiles
# its shaders the same way every run (the warm-up frame absorbs the compile).
MALLOC_TUNABLES = ("glibc.malloc.trim_threshold=4294967295:glibc.malloc.mmap_threshold=4294967295:"
                   "glibc.malloc.top_pad=268435456")

# Checksum tolerances: covered fraction and passed fragments within 0.1 % (the two rasterizers'
# fill rules and snapping differ slightly on edges), sum of normal.z within 1e-3 relative.
COUNT_TOLERANCE = 1e-3
NORMAL_TOLERANCE = 1e-3


def run_json(cmd, env):
    proc = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if proc.returncode != 0:
        raise RuntimeError("%s exited %d: %s" % (" ".join(cmd), proc.returncode, proc.stderr.strip()))
    lines = [l for l in proc.stdout.splitlines() if l.strip().startswith("{")]
    if len(lines) != 1:
        raise RuntimeError("%s printed %d JSON lines, expected 1:\n%s" % (" ".join(cmd), len(lines), proc.stdout))
    return json.loads(lines[0])


def rel_diff(a, b):
    if a == b:
        return 0.0
    return abs(a - b) / max(abs(a), abs(b))


def checksum_problems(g, l):
    problems = []
    if rel_diff(g["covered"], l["covered"]) > COUNT_TOLERANCE:
        problems.append("covered %.6f vs %.6f" % (g["covered"], l["covered"]))
    if rel_diff(g["passed_fragments"], l["passed_fragments"]) > COUNT_TOLERANCE:
        problems.append("passed %d vs %d" % (g["passed_fragments"], l["passed_fragments"]))
    if rel_diff(g["sum_normal_z"], l["sum_normal_z"]) > NORMAL_TOLERANCE:
        problems.append("sum normal.z %.3f vs %.3f" % (g["sum_normal_z"], l["sum_normal_z"]))
    return problems


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    # Default: the release preset's folder of this checkout, wherever the script is run from.
    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    ap.add_argument("build_dir", nargs="?", default=os.path.join(repo, "build", "release"),
                    help="CMake build folder holding perf/gloam_bench_frame and perf/peer/gl_peer "
                         "(default: build/release of this checkout)")
    ap.add_argument("--gloam", help="gloam_bench_frame binary (default: BUILD_DIR/perf/gloam_bench_frame)")
    ap.add_argument("--peer", help="gl_peer binary (default: BUILD_DIR/perf/peer/gl_peer)")
    ap.add_argument("--threads", type=int, default=2, help="threads for both renderers (default 2)")
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--frames", type=int, default=20, help="frames per run (best and median of these)")
    ap.add_argument("--rounds", type=int, default=3,
                    help="alternating runs per renderer and scene; each renderer's best and median "
                         "are the min and median over its rounds' values (default 3)")
    ap.add_argument("--scenes", nargs="+", default=DEFAULT_SCENES)
    ap.add_argument("--json", action="store_true", help="also print every run's JSON line")
    args = ap.parse_args()

    gloam_bin = args.gloam or os.path.join(args.build_dir, "perf", "gloam_bench_frame")
    peer_bin = args.peer or os.path.join(args.build_dir, "perf", "peer", "gl_peer")
    for b in (gloam_bin, peer_bin):
        if not os.access(b, os.X_OK):
            sys.exit("compare.py: %s is not an executable (build it, or pass --gloam / --peer)" % b)

    env = dict(os.environ)
    env["GLIBC_TUNABLES"] = MALLOC_TUNABLES
    env["MESA_SHADER_CACHE_DISABLE"] = "true"
    env["LP_NUM_THREADS"] = str(args.threads)
    env["EGL_PLATFORM"] = "surfaceless"
    env["GALLIUM_DRIVER"] = "llvmpipe"

    common = ["--size", args.size, "--frames", str(args.frames)]
    print("threads %d, %s, %d frames x %d rounds, GLIBC_TUNABLES=%s, MESA_SHADER_CACHE_DISABLE=true"
          % (args.threads, args.size, args.frames, args.rounds, MALLOC_TUNABLES))
    header = ("%-16s %9s %9s %9s %9s %8s %8s  %s"
              % ("scene", "gloam", "gloam", "llvmpipe", "llvmpipe", "speedup", "speedup", "checksums"))
    sub = "%-16s %9s %9s %9s %9s %8s %8s" % ("", "best ms", "median", "best ms", "median", "best", "median")
    print(header)
    print(sub)

    failed = False
    speedups = []
    for scene in args.scenes:
        runs = {"gloam": [], "llvmpipe": []}
        try:
            for r in range(args.rounds):
                # Alternate which goes first so neither always runs on the warmer / quieter side.
                order = ["gloam", "llvmpipe"] if r % 2 == 0 else ["llvmpipe", "gloam"]
                for who in order:
                    if who == "gloam":
                        cmd = [gloam_bin, "--scene", scene, "--threads", str(args.threads)] + common
                    else:
                        cmd = [peer_bin, "--scene", scene] + common
                    j = run_json(cmd, env)
                    if args.json:
                        print(json.dumps(j))
                    runs[who].append(j)
        except RuntimeError as e:
            print("%-16s run failed: %s" % (scene, e))
            failed = True
            continue
        g, l = runs["gloam"], runs["llvmpipe"]
        g_best = min(x["best_ms"] for x in g)
        l_best = min(x["best_ms"] for x in l)
        g_med = statistics.median(x["median_ms"] for x in g)
        l_med = statistics.median(x["median_ms"] for x in l)
        s_best = l_best / g_best if g_best > 0 else float("inf")
        s_med = l_med / g_med if g_med > 0 else float("inf")
        speedups += [s_best, s_med]
        problems = checksum_problems(g[-1], l[-1])
        # Each renderer must also agree with itself from run to run (deterministic output).
        for who, rs in runs.items():
            keys = ("covered", "passed_fragments", "sum_normal_z")
            if any(tuple(x[k] for k in keys) != tuple(rs[0][k] for k in keys) for x in rs):
                problems.append("%s checksums vary between runs" % who)
        check = "ok" if not problems else "MISMATCH: " + "; ".join(problems)
        failed |= bool(problems)
        print("%-16s %9.2f %9.2f %9.2f %9.2f %7.2fx %7.2fx  %s"
              % (scene, g_best, g_med, l_best, l_med, s_best, s_med, check))
        sys.stdout.flush()

    if speedups:
        print("min speedup vs llvmpipe: %.2f" % min(speedups))
    else:
        print("min speedup vs llvmpipe: n/a")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
