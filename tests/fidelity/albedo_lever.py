#!/usr/bin/python3
"""How much a change of colour changes a print's render, pixel by pixel.

  tests/fidelity/albedo_lever.py --work DIR --case suzanne-30mm --radius 2 --light top \
      --a suzanne-30mm-r0.5-mainmatched-top --b suzanne-30mm-r0.5-thinmatched-top

Two coloured prints of the same mesh (run_cases.py's PLYs and renders in --work, two seeds
each): per pixel the ratio of their colours as the view sees them (render_print.py --material
albedo, cached) against the ratio of their rendered luminance, binned by the colour ratio. Where
the print is albedo x shading (the engine's model, and the image-space model's) the two ratios
agree; where they do not, colour is a weaker lever than the model thinks.
"""

import argparse
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from fidelity_measure import luminance  # noqa: E402
from image_model import albedo_image, render_name  # noqa: E402

BINS = ((0.3, 0.5), (0.5, 0.65), (0.65, 0.8), (0.8, 0.95), (0.95, 1.05), (1.05, 1.25), (1.25, 2.0))


def mean_luminance(work, tag, material, radius, light, pixels, samples):
    return sum(luminance(np.load(os.path.join(work, render_name(tag, material, radius, light,
                                                                    "front", seed, pixels,
                                                                    samples)))["rgba"])
               for seed in (1, 2)) / 2


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--work", required=True)
    p.add_argument("--case", required=True, help="mesh-size tag of the plain renders")
    p.add_argument("--radius", type=float, required=True)
    p.add_argument("--light", required=True)
    p.add_argument("--a", required=True, help="tag of the reference print")
    p.add_argument("--b", required=True, help="tag of the print with changed colours")
    p.add_argument("--pixels", type=int, default=256)
    p.add_argument("--samples", type=int, default=128)
    args = p.parse_args()
    albedo_a, alpha = albedo_image(args.work, os.path.join(args.work, args.a + ".ply"), "front",
                                   args.pixels)
    albedo_b, _ = albedo_image(args.work, os.path.join(args.work, args.b + ".ply"), "front",
                               args.pixels)
    ya, yb = (mean_luminance(args.work, t, "sss", args.radius, args.light, args.pixels,
                             args.samples) for t in (args.a, args.b))
    yo = mean_luminance(args.work, args.case, "opaque", 0, args.light, args.pixels, args.samples)
    ratio = albedo_b[..., 0] / np.maximum(albedo_a[..., 0], 1e-3)
    inside = alpha > 0.999
    print("| colour ratio b / a | pixels | mean colour ratio | luminance ratio b / a | "
          "luminance opaque | a | b |")
    print("|---|---|---|---|---|---|---|")
    for lo, hi in BINS:
        sel = inside & (ratio > lo) & (ratio <= hi)
        if sel.sum() < 20:
            continue
        print(f"| {lo:g}-{hi:g} | {sel.sum()} | {ratio[sel].mean():.3f} | "
              f"{yb[sel].mean() / ya[sel].mean():.3f} | {yo[sel].mean():.3f} | "
              f"{ya[sel].mean():.3f} | {yb[sel].mean():.3f} |")


if __name__ == "__main__":
    main()
