#!/usr/bin/env python3
"""Speed against error for one Gloam pass (issue 3's harness).

For a pass, a scene, a camera and a list of quality settings, runs the pass several times (median
and spread of its time, thread count stated), measures its error against a cached reference and
writes CSV and JSON, plus a plot of time against error (PNG, when matplotlib is installed:
Debian's python3-matplotlib; `./dev harness` installs it).

The reference is made once with many samples and kept outside the repository, in
$GLOAM_CACHE (default ~/.cache/gloam), keyed by scene, camera, size, pass and definition. A
reference's own remaining error is reported (its mean standard error), so a reader knows how far
it is from converged.

Passes: `ss-diffuse` (the screen-space diffuse's settings against its brute force, SS_SETTINGS);
the Embree references themselves (`ao`, `ao-heightfield`, `ao-screenspace`,
`sun-visibility`, `irradiance`, `reflection`, `full`), whose quality setting is the sample count;
`ao-family`: LSAO's settings and plain horizon marching as two more curves beside the 3D AO
reference's, all measured against the same cached high-spp 3D reference; `shadow`: the sun's
cascaded shadow maps over resolution and filter size against the ray-traced sun visibility. The references' setting is the sample count: their curve (1, 4, 16, 64, 256
spp by default) is the baseline every later pass (LSAO, GI, SSR) is plotted against. The error is
measured on one layer (--layer; by default the pass's main one: ao, irradiance, reflection,
color), over the covered pixels.

Usage: perf/harness.py BUILD_DIR --pass ao [--scene room] [--camera overview] [--size 320x180]
       [--threads 2] [--spp 1,4,16,64,256] [--reference-spp 4096] [--repeat 3] [--out DIR]
       [--layer NAME] [--reference-args "--no-sky --max-bounces 4"]
Python 3 standard library (plus matplotlib for the plot). Exit status 0, or 1 when a run failed.
"""
import argparse
import csv
import hashlib
import json
import os
import shlex
import statistics
import subprocess
import sys
import time


# The layer each pass is measured on by default.
MAIN_LAYER = {"ao": "ao", "ao-heightfield": "ao", "ao-screenspace": "ao", "irradiance": "irradiance",
              "reflection": "reflection", "full": "color", "ao-family": "ao", "sun-visibility": "sun_visibility",
              "shadow": "sun_visibility", "ss-diffuse": "ss_diffuse"}
# ao-family: the AO methods as curves against the same 3D reference. Each setting is a list of
# 'gloam render' options; the time is the sum of the AO pass's stages (the last of 2 frames).
LSAO_SETTINGS = [("18 dirs, step 20", ["--ao-full", "--ao-directions", "18", "--ao-step", "20"]),
                 ("36 dirs, step 20", ["--ao-full", "--ao-directions", "36", "--ao-step", "20"]),
                 ("36 dirs, step 10 (QB)", ["--ao-full", "--ao-directions", "36"]),
                 ("72 dirs, step 10", ["--ao-full", "--ao-directions", "72"]),
                 ("72 dirs, step 5", ["--ao-full", "--ao-directions", "72", "--ao-step", "5"]),
                 ("36 dirs, half resolution (default)", []),
                 ("36 dirs, half resolution, step 5", ["--ao-step", "5"])]
HORIZON_SETTINGS = [("2x4", ["--ao-horizon", "2x4"]), ("4x8", ["--ao-horizon", "4x8"]),
                    ("8x16", ["--ao-horizon", "8x16"]), ("16x32", ["--ao-horizon", "16x32"])]
# shadow: the sun's cascaded shadow maps (texels a side x bilinear taps a side) against the
# ray-traced visibility of the same pixels; the time is the sum of the shadow passes (cascades,
# fit, lookup) of the last of 2 frames.
SHADOW_SETTINGS = [("%d texels, pcf %d" % (res, pcf), ["--shadow-size", str(res), "--pcf", str(pcf)])
                   for pcf in (1, 2, 3) for res in (512, 1024, 2048, 4096)]
# ss-diffuse: the screen-space diffuse E_ss of LSAO's settings (the lit frame, its GI volume from
# the render's cache), against the brute force of the same frame's lit buffer (gloam render
# --ss-reference, cached), whose own curve over slices is the baseline. The time is the sum of
# LSAO's stages, the resolve and its compose (the last of 2 frames).
SS_SETTINGS = [("half resolution (default)", []),
               ("half resolution, step 5", ["--ao-step", "5"]),
               ("full, step 20", ["--ao-full", "--ao-step", "20"]),
               ("full, step 10 (QB)", ["--ao-full"]),
               ("full, step 5", ["--ao-full", "--ao-step", "5"]),
               ("full, stack 16", ["--ao-full", "--ao-stack", "16"]),
               ("full, facing weight", ["--ao-full", "--ss-facing"])]
SS_REFERENCE_SLICES = [4, 8, 16, 32]

# Bumped when a reference's definition changes (estimator, lights, materials), so cached
# references made by an older binary are not reused.
DEFINITION_VERSION = 2


def run(cmd):
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if proc.returncode != 0:
        raise RuntimeError("%s exited %d: %s" % (" ".join(cmd), proc.returncode, proc.stderr.strip()))
    return proc.stdout


def run_family(args, gloam, common, ref_exr, layer, rows):
    """The screen-space AO methods (LSAO, horizon marching) as curves beside the reference's."""
    # 'gloam render' takes the scene, camera, size and threads of 'gloam reference', and the
    # falloff radius under its own name.
    render_common = []
    skip = False
    for i, c in enumerate(common):
        if skip:
            skip = False
            continue
        if c == "--radius":
            render_common += ["--ao-radius", common[i + 1]]
            skip = True
        elif c == "--no-falloff":
            render_common.append("--ao-no-falloff")
        else:
            render_common.append(c)
    for method, settings in (("LSAO", LSAO_SETTINGS), ("horizon marching", HORIZON_SETTINGS)):
        for label, setting in settings:
            name = "-".join(x.lstrip("-") for x in setting)
            exr = os.path.join(args.out, "family-%s.exr" % name)
            png = os.path.join(args.out, "family-%s.png" % name)
            stats_json = os.path.join(args.out, "family-%s.stats.json" % name)
            times = []
            for _ in range(args.repeat):
                run([gloam, "render", "--frames", "2", "--no-gi", "--no-direct", "--out", exr, "--png", png,
                     "--stats", stats_json] + render_common + setting)
                with open(stats_json) as f:
                    st = json.load(f)
                times.append(sum(v for k, v in st["passes_ms"].items() if k.startswith("lsao") or k == "ao.horizon"))
            metrics_json = os.path.join(args.out, "family-%s.metrics.json" % name)
            run([gloam, "compare", exr, ref_exr, "--layer", layer, "--mask", "coverage", "--json", metrics_json])
            with open(metrics_json) as f:
                m = json.load(f)
            rows.append({"pass": args.pass_name, "method": method, "layer": layer, "setting": label,
                         "spp": 0, "threads": st["threads"], "median_ms": statistics.median(times),
                         "min_ms": min(times), "max_ms": max(times), "runs": len(times), "rmse": m.get("rmse"),
                         "mae": m.get("mae"), "relmse": m.get("rel_mse"), "psnr_db": m.get("psnr"),
                         "ssim": m.get("ssim"), "max_error": m.get("max_error")})


def run_shadow(args, gloam, common, ref_exr, layer, rows):
    """The cascades' settings as curves (one per filter size) beside the reference's."""
    render_common = [c for c in common]
    for label, setting in SHADOW_SETTINGS:
        name = "-".join(x.lstrip("-") for x in setting)
        exr = os.path.join(args.out, "shadow-%s.exr" % name)
        png = os.path.join(args.out, "shadow-%s.png" % name)
        stats_json = os.path.join(args.out, "shadow-%s.stats.json" % name)
        times = []
        for _ in range(args.repeat):
            run([gloam, "render", "--frames", "2", "--no-gi", "--no-ao", "--out", exr, "--png", png,
                 "--stats", stats_json] + render_common + setting)
            with open(stats_json) as f:
                st = json.load(f)
            times.append(sum(v for k, v in st["passes_ms"].items() if k.startswith("shadow")))
        metrics_json = os.path.join(args.out, "shadow-%s.metrics.json" % name)
        run([gloam, "compare", exr, ref_exr, "--layer", layer, "--mask", "coverage", "--json", metrics_json])
        with open(metrics_json) as f:
            m = json.load(f)
        rows.append({"pass": args.pass_name, "method": "cascades, pcf %s" % setting[3], "layer": layer, "setting": label,
                     "spp": 0, "threads": st["threads"], "median_ms": statistics.median(times),
                     "min_ms": min(times), "max_ms": max(times), "runs": len(times), "rmse": m.get("rmse"),
                     "mae": m.get("mae"), "relmse": m.get("rel_mse"), "psnr_db": m.get("psnr"),
                     "ssim": m.get("ssim"), "max_error": m.get("max_error"),
                     "fraction_over_half": m.get("fraction_over_0.5")})


def run_ss(args, gloam, common, rows):
    """E_ss of LSAO's settings and the brute force's over slices, against the brute force's at
    --reference-spp slices (capped at 256; more than SS_REFERENCE_SLICES' last), all of the same
    lit frame."""
    slices = min(args.reference_spp, 256)
    render_common = [c for c in common if c != "--quiet"] + ["--quiet"]
    key = hashlib.sha256(json.dumps({"pass": "ss-diffuse", "scene": os.path.abspath(args.scene) if os.path.exists(
        args.scene) else args.scene, "camera": args.camera, "size": args.size, "slices": slices,
        "definition": DEFINITION_VERSION}, sort_keys=True).encode()).hexdigest()[:16]
    cache = os.environ.get("GLOAM_CACHE", os.path.join(os.path.expanduser("~"), ".cache", "gloam"))
    ref_exr = os.path.join(cache, "ss-reference-%s.exr" % key)
    if not os.path.exists(ref_exr):
        print("making the brute-force E_ss (%d slices), cached as %s" % (slices, ref_exr), file=sys.stderr)
        run([gloam, "render", "--frames", "1", "--ss-reference", str(slices), "--out", ref_exr + ".tmp.exr"] + render_common)
        os.replace(ref_exr + ".tmp.exr", ref_exr)
    settings = [("LSAO", label, s) for label, s in SS_SETTINGS] + \
               [("brute force (slices)", "%d slices" % n, ["--ss-reference", str(n)]) for n in SS_REFERENCE_SLICES]
    for method, label, setting in settings:
        name = "ss-" + ("-".join(x.lstrip("-") for x in setting) or "default")
        exr = os.path.join(args.out, name + ".exr")
        stats_json = os.path.join(args.out, name + ".stats.json")
        times = []
        for _ in range(args.repeat):
            run([gloam, "render", "--frames", "2", "--out", exr, "--stats", stats_json] + render_common + setting)
            with open(stats_json) as f:
                st = json.load(f)
            times.append(sum(v for k, v in st["passes_ms"].items()
                             if k.startswith("lsao") or k in ("compose.ss", "ss_diffuse.reference")))
        metrics_json = os.path.join(args.out, name + ".metrics.json")
        run([gloam, "compare", exr, ref_exr, "--layer", "ss_diffuse", "--mask", "coverage", "--json", metrics_json])
        with open(metrics_json) as f:
            m = json.load(f)
        rows.append({"pass": args.pass_name, "method": method, "layer": "ss_diffuse", "setting": label, "spp": 0,
                     "threads": st["threads"], "median_ms": statistics.median(times), "min_ms": min(times),
                     "max_ms": max(times), "runs": len(times), "rmse": m.get("rmse"), "mae": m.get("mae"),
                     "relmse": m.get("rel_mse"), "psnr_db": m.get("psnr"), "ssim": m.get("ssim"),
                     "max_error": m.get("max_error")})
    return slices


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("build_dir")
    ap.add_argument("--pass", dest="pass_name", required=True, choices=list(MAIN_LAYER))
    ap.add_argument("--layer", default="", help="the layer the error is measured on")
    ap.add_argument("--reference-args", default="",
                    help="more 'gloam reference' options for every run (lights, bounces), part of the cache key")
    ap.add_argument("--scene", default="room")
    ap.add_argument("--camera", default="")
    ap.add_argument("--size", default="320x180")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--spp", default="1,4,16,64,256", help="comma-separated sample counts")
    ap.add_argument("--reference-spp", type=int, default=4096)
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per setting (median and spread)")
    ap.add_argument("--radius", type=float, default=2.0)
    ap.add_argument("--no-falloff", action="store_true")
    ap.add_argument("--out", default="out/harness")
    args = ap.parse_args()

    gloam = os.path.join(args.build_dir, "apps", "gloam")
    if not os.access(gloam, os.X_OK):
        print("harness: %s not found (build first: ./dev build)" % gloam, file=sys.stderr)
        return 1
    os.makedirs(args.out, exist_ok=True)
    common = [args.scene] if args.scene else []
    if args.camera:
        common += ["--camera", args.camera]
    common += ["--size", args.size, "--threads", str(args.threads), "--quiet"]
    is_ao = args.pass_name.startswith("ao")
    if is_ao:
        common += ["--radius", repr(args.radius)]
        if args.no_falloff:
            common.append("--no-falloff")
    extra = shlex.split(args.reference_args)
    common += extra
    layer = args.layer or MAIN_LAYER[args.pass_name]

    rows = []
    if args.pass_name == "ss-diffuse":
        slices = run_ss(args, gloam, common, rows)
        return write_outputs(args, rows, layer, extra, {"mean_stderr": 0.0, "camera": args.camera or "default"},
                             "brute-force E_ss, %d slices" % slices, "ss-diffuse")
    ref_pass = {"ao-family": "ao", "shadow": "sun-visibility"}.get(args.pass_name, args.pass_name)
    # The cached reference: keyed by everything that defines it (not by the thread count: the
    # output does not depend on it).
    key_text = json.dumps({"pass": ref_pass, "scene": os.path.abspath(args.scene) if os.path.exists(args.scene)
                           else args.scene, "camera": args.camera, "size": args.size, "radius": args.radius if is_ao else None,
                           "falloff": (not args.no_falloff) if is_ao else None, "spp": args.reference_spp,
                           "args": extra, "definition": DEFINITION_VERSION}, sort_keys=True)
    key = hashlib.sha256(key_text.encode()).hexdigest()[:16]
    cache = os.environ.get("GLOAM_CACHE", os.path.join(os.path.expanduser("~"), ".cache", "gloam"))
    os.makedirs(cache, exist_ok=True)
    ref_exr = os.path.join(cache, "reference-%s.exr" % key)
    ref_json = os.path.join(cache, "reference-%s.json" % key)
    if not (os.path.exists(ref_exr) and os.path.exists(ref_json)):
        print("making the reference (%d spp), cached as %s" % (args.reference_spp, ref_exr), file=sys.stderr)
        run([gloam, "reference", "--pass", ref_pass, "--spp", str(args.reference_spp), "--out", ref_exr,
             "--stats", ref_json] + common)
        with open(ref_json.replace(".json", ".key.json"), "w") as f:
            f.write(key_text + "\n")
    with open(ref_json) as f:
        ref_stats = json.load(f)

    if args.pass_name == "ao-family":
        run_family(args, gloam, common, ref_exr, layer, rows)
    if args.pass_name == "shadow":
        run_shadow(args, gloam, common, ref_exr, layer, rows)
    for spp in [int(s) for s in args.spp.split(",") if s]:
        times = []
        test_exr = os.path.join(args.out, "%s-%dspp.exr" % (args.pass_name, spp))
        stats_json = os.path.join(args.out, "%s-%dspp.stats.json" % (args.pass_name, spp))
        for _ in range(args.repeat):
            run([gloam, "reference", "--pass", ref_pass, "--spp", str(spp), "--out", test_exr,
                 "--stats", stats_json] + common)
            with open(stats_json) as f:
                st = json.load(f)
            times.append(st["build_ms"] + st["trace_ms"])
        metrics_json = os.path.join(args.out, "%s-%dspp.metrics.json" % (args.pass_name, spp))
        run([gloam, "compare", test_exr, ref_exr, "--layer", layer, "--mask", "coverage", "--json", metrics_json])
        with open(metrics_json) as f:
            m = json.load(f)
        rows.append({"pass": args.pass_name, "method": "reference (Embree)", "layer": layer, "setting": "%d spp" % spp, "spp": spp, "threads": st["threads"],
                     "median_ms": statistics.median(times), "min_ms": min(times), "max_ms": max(times),
                     "runs": len(times), "rmse": m.get("rmse"), "mae": m.get("mae"), "relmse": m.get("rel_mse"),
                     "psnr_db": m.get("psnr"), "ssim": m.get("ssim"), "max_error": m.get("max_error"),
                     "fraction_over_half": m.get("fraction_over_0.5")})

    return write_outputs(args, rows, layer, extra, ref_stats, "%d-spp reference" % args.reference_spp, ref_pass)


def write_outputs(args, rows, layer, extra, ref_stats, ref_label, ref_pass):
    """CSV, JSON, the table on stdout and the plot."""
    base = os.path.join(args.out, "%s-%s" % (args.pass_name, args.size))
    for r in rows:
        r.setdefault("fraction_over_half", None)
    with open(base + ".csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    summary = {"pass": args.pass_name, "layer": layer, "reference_args": extra, "scene": args.scene, "camera": args.camera or ref_stats["camera"],
               "size": args.size, "threads": args.threads, "reference": {"spp": args.reference_spp, "what": ref_label,
               "mean_stderr": ref_stats["mean_stderr"]}, "machine_note": "time is build + trace of gloam reference",
               "date": time.strftime("%Y-%m-%d"), "rows": rows}
    with open(base + ".json", "w") as f:
        json.dump(summary, f, indent=2)

    print("%s (layer %s) on %s (camera %s), %s, %d threads; reference: %s, its mean standard error %.5f" % (
        args.pass_name, layer, args.scene, summary["camera"], args.size, args.threads, ref_label,
        ref_stats["mean_stderr"]))
    print("%-18s %-24s %10s %10s %10s %10s %10s %8s %10s" % ("method", "setting", "median ms", "spread ms", "RMSE", "MAE",
                                                               "PSNR dB", "SSIM", "err > 0.5"))
    for r in rows:
        print("%-18s %-24s %10.2f %10.2f %10.5f %10.5f %10.2f %8.4f %10.5f" % (
            r["method"], r["setting"], r["median_ms"], r["max_ms"] - r["min_ms"], r["rmse"], r["mae"],
            r["psnr_db"] if r["psnr_db"] is not None else float("inf"), r["ssim"], r.get("fraction_over_half") or 0.0))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("(no plot: install python3-matplotlib)", file=sys.stderr)
        print("wrote %s.csv and %s.json" % (base, base))
        return 0
    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    for method in dict.fromkeys(r["method"] for r in rows):
        mine = [r for r in rows if r["method"] == method]
        label = "%s (Embree, spp)" % ref_pass if method.startswith("reference") else method
        ax.loglog([r["median_ms"] for r in mine], [r["rmse"] for r in mine], "o-", label=label)
    for r in rows:
        ax.annotate(r["setting"], (r["median_ms"], r["rmse"]), textcoords="offset points", xytext=(4, 4), fontsize=6,
                    rotation=30)
    ax.set_xlabel("time per frame, ms (median of %d, %d threads)" % (args.repeat, args.threads))
    ax.set_ylabel("RMSE against the %s" % ref_label)
    ax.set_title("%s (%s): %s %s" % (args.pass_name, layer, os.path.basename(args.scene), args.size), fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(base + ".png")
    print("wrote %s.csv, %s.json and %s.png" % (base, base, base))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except RuntimeError as e:
        print("harness: %s" % e, file=sys.stderr)
        sys.exit(1)
