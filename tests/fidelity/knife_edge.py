#!/usr/bin/python3
"""Measures what the renderer's scattering radius R means as a blur, with knife edges.

  tests/fidelity/knife_edge.py [--radii 0.5,1,2] [--samples 256] [--work DIR]

For each R it renders (Blender, knife_edge_scene.py) a light edge on a slab of albedo 0.5 and
an albedo edge (0.2 | 0.8) under a uniform sky, and prints for each: the 10-90 % and 25-75 %
widths of the edge spread, the Gaussian sigma that fits the edge best in least squares, and
each as a multiple of R. The engine's scattering radius is a Gaussian sigma; the light edge's
least-squares sigma is the correspondence the fidelity benchmark uses (engine radius_mm =
k x R). An albedo edge as wide as the light edge means the material blurs its own colour too.
"""

import argparse
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def erf_edge(x, centre, sigma):
    return 0.5 * (1 + np.array([math.erf((v - centre) / (sigma * math.sqrt(2))) for v in x]))


def edge_figures(x_mm, profile):
    n = len(profile)
    low, high = profile[: n // 10].mean(), profile[-n // 10:].mean()
    edge = (profile - low) / (high - low)

    def crossing(level):
        i = int(np.argmax(edge >= level))
        if i == 0:
            return x_mm[0]
        t = (level - edge[i - 1]) / (edge[i] - edge[i - 1])
        return x_mm[i - 1] + t * (x_mm[i] - x_mm[i - 1])

    w1090 = crossing(0.9) - crossing(0.1)
    w2575 = crossing(0.75) - crossing(0.25)
    centre = crossing(0.5)
    best = min(((float(np.sum((edge - erf_edge(x_mm, centre, s)) ** 2)), s)
                for s in np.geomspace(0.005, 5.0, 400)))[1]
    return {"w10_90_mm": w1090, "w25_75_mm": w2575, "sigma_fit_mm": best,
            "contrast": float(high / low) if low > 0 else float("inf")}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--radii", default="0.5,1,2")
    p.add_argument("--samples", type=int, default=256)
    p.add_argument("--work", default=None)
    p.add_argument("--blender", default="blender")
    args = p.parse_args()
    work = args.work or tempfile.mkdtemp(prefix="knife-edge-")
    os.makedirs(work, exist_ok=True)
    print("| edge | R mm | 10-90 % mm | 25-75 % mm | fitted sigma mm | sigma / R |")
    print("|---|---|---|---|---|---|")
    for radius in [float(r) for r in args.radii.split(",")]:
        window = max(6.0, 12.0 * radius)
        for edge in ("light", "albedo"):
            out = os.path.join(work, f"edge-{edge}-{radius:g}.npz")
            if not os.path.exists(out):
                subprocess.run([args.blender, "-b", "--factory-startup", "-P",
                                os.path.join(HERE, "knife_edge_scene.py"), "--", "--edge", edge,
                                "--radius-mm", str(radius), "--out", out, "--window-mm",
                                str(window), "--samples", str(args.samples)],
                               check=True, stdout=subprocess.DEVNULL)
            d = np.load(out)
            f = edge_figures(d["x_mm"], d["profile"])
            print(f"| {edge} | {radius:g} | {f['w10_90_mm']:.3f} | {f['w25_75_mm']:.3f} | "
                  f"{f['sigma_fit_mm']:.3f} | {f['sigma_fit_mm'] / radius:.3f} |", flush=True)


if __name__ == "__main__":
    sys.exit(main())
