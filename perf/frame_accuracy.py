#!/usr/bin/env python3
"""The lit frame against the path-traced one, end to end (the README's accuracy table).

For each scene: `gloam reference --pass full` and `--pass irradiance` (made once, cached in
$GLOAM_CACHE, default ~/.cache/gloam, keyed by their command line), `gloam render --components`
at the same size and camera, then `gloam compare`:
- final against color: relMSE on the linear HDR scaled by the frame's exposure (so that the
  metric's 0.01 acts at the display's scale), and PSNR and SSIM of the tone-mapped images
  (--tonemap EV: the frame's own exposure, PBR Neutral, sRGB);
- the irradiance split: frame_direct (the sun, the punctual and the area lights) and frame_indirect (AO x the
  GI volume) against the reference's layers of the same names (MAE and relMSE, unscaled);
- a side-by-side picture and a heat map of each scene in the output folder.

With --no-area-lights, the small emitters light the frame through the GI volume alone (render,
bake and the irradiance split all take the option), to compare against their analytic default.

Usage: perf/frame_accuracy.py BUILD_DIR [--out DIR] [--scenes room,cornell,san-miguel,staircase]
       [--shared ../shared] [--no-area-lights] [--render-args "--no-ss-diffuse"]
Python 3 standard library. Prints a Markdown table; exit status 1 when a run failed.
"""
import argparse
import hashlib
import json
import os
import subprocess
import sys

SKY = "0.5,0.6,0.8,0.9,0.9,0.9,0.2,0.2,0.2"


def scenes(shared):
    sm = os.path.join(shared, "scenes", "san-miguel", "san-miguel-textured.glb")
    return {
        "room": {"scene": "room", "args": [], "size": "320x180", "full_spp": 4096, "irr_spp": 256},
        "cornell": {"scene": os.path.join(shared, "scenes", "cornell-box", "cornell-box.glb"), "args": [],
                    "size": "256x256", "full_spp": 4096, "irr_spp": 256},
        "san-miguel": {"scene": sm, "args": ["--camera", "sanmiguel (Camera09)", "--no-emission", "--sky", SKY],
                       "size": "320x180", "full_spp": 1024, "irr_spp": 128},
        "staircase": {"scene": os.path.join(shared, "scenes", "staircase", "staircase.glb"), "args": [],
                      "size": "180x320", "full_spp": 1024, "irr_spp": 256},
    }


def run(cmd):
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if proc.returncode != 0:
        raise RuntimeError("%s exited %d: %s" % (" ".join(cmd), proc.returncode, proc.stderr.strip()))
    return proc.stdout


def metrics(gloam, out, test, ref, extra):
    path = os.path.join(out, "m.json")
    run([gloam, "compare", test, ref, "--mask", "coverage", "--json", path] + extra)
    with open(path) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("build_dir")
    ap.add_argument("--out", default="out/frame-accuracy")
    ap.add_argument("--scenes", default="room,cornell,san-miguel,staircase")
    ap.add_argument("--shared", default=os.path.join(os.path.dirname(__file__), "..", "..", "shared"))
    ap.add_argument("--no-area-lights", action="store_true")
    ap.add_argument("--render-args", default="", help="more 'gloam render' options, e.g. --no-ss-diffuse")
    args = ap.parse_args()
    area = ["--no-area-lights"] if args.no_area_lights else []
    gloam = os.path.join(args.build_dir, "apps", "gloam")
    os.makedirs(args.out, exist_ok=True)
    cache = os.environ.get("GLOAM_CACHE", os.path.join(os.path.expanduser("~"), ".cache", "gloam"))
    os.makedirs(cache, exist_ok=True)
    table = []
    all_scenes = scenes(args.shared)
    for name in args.scenes.split(","):
        s = all_scenes[name]
        if s["scene"] != "room" and not os.path.exists(s["scene"]):
            print("skipping %s: %s not found" % (name, s["scene"]), file=sys.stderr)
            continue
        common = [s["scene"], "--size", s["size"]] + s["args"]
        refs = {}
        for ref_pass, spp in (("full", s["full_spp"]), ("irradiance", s["irr_spp"])):
            # The full pass is the same image either way; the irradiance split moves the area
            # lights between frame_direct and frame_indirect.
            split = area + ["area-split 1"] if ref_pass == "irradiance" else []
            cmd = ["reference"] + common + ["--pass", ref_pass, "--spp", str(spp)] + split[:-1]
            key = hashlib.sha256(json.dumps([os.path.abspath(s["scene"]) if s["scene"] != "room" else "room"] + cmd[2:] +
                                            ["frame-accuracy 1"] + split[-1:]).encode()).hexdigest()[:16]
            path = os.path.join(cache, "frame-ref-%s.exr" % key)
            if not os.path.exists(path):
                print("making %s's %s reference (%d spp), cached as %s" % (name, ref_pass, spp, path), file=sys.stderr)
                run([gloam] + cmd + ["--out", path + ".tmp.exr", "--quiet"])
                os.replace(path + ".tmp.exr", path)
            refs[ref_pass] = path
        exr = os.path.join(args.out, "%s.exr" % name)
        stats = os.path.join(args.out, "%s.json" % name)
        run([gloam, "render"] + common + area + args.render_args.split() + ["--components", "--frames", "1", "--quiet", "--out", exr, "--png",
                                          os.path.join(args.out, "%s.png" % name), "--stats", stats])
        with open(stats) as f:
            ev = json.load(f)["exposure_ev"]
        final = metrics(gloam, args.out, exr, refs["full"], ["--layer", "final", "--ref-layer", "color",
                                                            "--exposure", repr(ev), "--heatmap",
                                                            os.path.join(args.out, "%s-heat.png" % name)])
        shown = metrics(gloam, args.out, exr, refs["full"], ["--layer", "final", "--ref-layer", "color", "--tonemap",
                                                            repr(ev), "--side-by-side",
                                                            os.path.join(args.out, "%s-side-by-side.png" % name)])
        direct = metrics(gloam, args.out, exr, refs["irradiance"], ["--layer", "frame_direct"])
        indirect = metrics(gloam, args.out, exr, refs["irradiance"], ["--layer", "frame_indirect"])
        table.append((name, s["size"], s["full_spp"], ev, final["rel_mse"], shown["psnr"], shown["ssim"],
                      direct["mae"], direct["rel_mse"], indirect["mae"], indirect["rel_mse"]))
    print("| scene | size, reference spp | EV | final relMSE (exposed HDR) | PSNR dB (tone-mapped) | SSIM (tone-mapped) "
          "| direct MAE / relMSE | indirect MAE / relMSE |")
    print("|---|---|---|---|---|---|---|---|")
    for r in table:
        print("| %s | %s, %d | %+.3f | %.3f | %.1f | %.3f | %.4f / %.3f | %.4f / %.3f |" % r)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except RuntimeError as e:
        print("frame_accuracy: %s" % e, file=sys.stderr)
        sys.exit(1)
