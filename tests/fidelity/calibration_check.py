#!/usr/bin/python3
"""The material calibration (issue 11) judged by the print simulator: does `countershade
calibrate fit` read a path tracer's scattering radius back from a render of the plate?

For each renderer radius R: the plate from `countershade calibrate make`, rendered from above
with random-walk scattering of radius R (render_print.py, --view top), turned into an 8-bit
sRGB PNG as a camera would write it, fitted with `countershade calibrate fit`. The knife edge
says the engine's Gaussian radius for R is 0.246 R (README.md, "What the renderer's material
does"); the table shows the fitted radius against it, with the fit's goodness and the scale it
gave the model's contrast, and the same fit with the model's contrast fixed.

  tests/fidelity/calibration_check.py [--radii 0.5,1,2] [--light uniform|top] [--pixels 768]
      [--samples 128] [--work /tmp/countershade-calibration]

A benchmark, not a test: renders of 768 px at 128 samples take 4 to 6 minutes each on 2 cores.
"""

import argparse
import json
import os
import shlex
import struct
import subprocess
import sys
import zlib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
GAUSSIAN_PER_WALK_RADIUS = 0.246


def run(command):
    result = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if result.returncode != 0:
        raise SystemExit(f"failed ({result.returncode}): {shlex.join(command)}\n{result.stdout}")
    return result.stdout


def write_srgb_png(path, linear_rgb):
    """An 8-bit RGB PNG of linear values, sRGB-encoded (zlib and struct: no imaging library)."""
    lin = np.clip(linear_rgb, 0, None)
    srgb = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * np.power(lin, 1 / 2.4) - 0.055)
    rgb8 = np.clip(np.round(srgb * 255), 0, 255).astype(np.uint8)
    height, width, _ = rgb8.shape
    raw = b"".join(b"\x00" + rgb8[y].tobytes() for y in range(height))

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    with open(path + ".part", "wb") as out:
        out.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) +
                  chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))
    os.replace(path + ".part", path)


def main():
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--radii", default="0.5,1,2", help="renderer random-walk radii R, mm")
    p.add_argument("--light", choices=("uniform", "top"), default="uniform")
    p.add_argument("--pixels", type=int, default=768)
    p.add_argument("--samples", type=int, default=128)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--engine", default=os.path.join(ROOT, "build", "cli", "countershade"))
    p.add_argument("--blender", default="blender")
    p.add_argument("--work", default="/tmp/countershade-calibration")
    args = p.parse_args()
    os.makedirs(args.work, exist_ok=True)
    plate = os.path.join(args.work, "plate.ply")
    run([args.engine, "calibrate", "make", "-o", plate, "--quiet"])

    print(f"plate 70 mm, top view, {args.light} light, {args.pixels} px, {args.samples} samples")
    print("| R mm | 0.246 R mm | fitted mm | fitted / 0.246 R | explained | model contrast x "
          "(grooves, bumps) | fixed contrast: fitted mm, explained |")
    print("|---|---|---|---|---|---|---|")
    for radius in [float(r) for r in args.radii.split(",")]:
        tag = f"plate-R{radius:g}-{args.light}-s{args.seed}-{args.pixels}px-{args.samples}spp"
        render = os.path.join(args.work, tag + ".npz")
        if not os.path.exists(render):
            run([args.blender, "-b", "--factory-startup", "-P",
                 os.path.join(HERE, "render_print.py"), "--", "--mesh", plate, "--out", render,
                 "--material", "sss", "--radius-mm", f"{radius:g}", "--light", args.light,
                 "--view", "top", "--pixels", str(args.pixels), "--samples", str(args.samples),
                 "--seed", str(args.seed)])
        photo = os.path.join(args.work, tag + ".png")
        write_srgb_png(photo, np.load(render)["rgba"][..., :3])
        fits = {}
        for variant, flags in (("free", []), ("fixed", ["--fixed-amplitude"])):
            out = os.path.join(args.work, f"{tag}-fit-{variant}.json")
            run([args.engine, "calibrate", "fit", photo, "--light", args.light, "--json", out,
                 "--quiet", *flags])
            with open(out) as f:
                fits[variant] = json.load(f)
        expected = GAUSSIAN_PER_WALK_RADIUS * radius
        free, fixed = fits["free"], fits["fixed"]
        bound = " (at the range's end)" if fixed["at_bound"] else ""
        print(f"| {radius:g} | {expected:.3f} | {free['radius_mm']:.3f} | "
              f"{free['radius_mm'] / expected:.2f} | {100 * free['explained']:.1f} % | "
              f"{free['amplitude']['grooves']:.2f}, {free['amplitude']['bumps']:.2f} | "
              f"{fixed['radius_mm']:.3f}{bound}, {100 * fixed['explained']:.1f} % |")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
