#!/usr/bin/python3
"""Measures how much light thin parts pass: slabs of thickness t from R / 8 to 16 R.

  tests/fidelity/thin.py [--radii 1] [--ratios 0.125,0.25,0.5,1,2,4,8,16] [--samples 256]
      [--albedo 0.5] [--work DIR]

For each renderer radius R and thickness t = ratio x R it renders (Blender, thin_scene.py) a
horizontal slab of albedo 0.5 with random-walk scattering, and a thick Lambertian one as the
reference, and prints, relative to the Lambertian top face under the same light:
  sky:   the top face under the uniform sky (both faces lit alike);
  kept:  the top face under light from above (the bottom face unlit): what a lit face keeps
         of its own light when some of it leaves through the far side;
  through: the bottom face under light from above: what came through from the lit face.
--albedo colours the slabs and the reference alike: whether a darker colour darkens the light
that comes through as much as the light a thick face reflects (the print model's albedo x
shading) shows as through at two albedos. A thick slab gives sky = kept = 1 and through = 0; sky - kept - through is the check that the
two lights agree (the sky lights both faces alike, so its top face gets kept + through).
"""

import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def luminance(args, work, thickness, radius, material, light, view):
    colour = "" if args.albedo == 0.5 else f"-a{args.albedo:g}"
    out = os.path.join(work, f"thin-{material}-t{thickness:g}-R{radius:g}-{light}-{view}-"
                       f"{args.samples}spp{colour}.npz")
    if not os.path.exists(out):
        subprocess.run([args.blender, "-b", "--factory-startup", "-P",
                        os.path.join(HERE, "thin_scene.py"), "--", "--thickness-mm",
                        f"{thickness:g}", "--radius-mm", f"{radius:g}", "--material", material,
                        "--light", light, "--view", view, "--out", out, "--samples",
                        str(args.samples), "--albedo", f"{args.albedo:g}"], check=True,
                       stdout=subprocess.DEVNULL)
    return float(np.load(out)["luminance"])


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--radii", default="1")
    p.add_argument("--ratios", default="0.125,0.25,0.5,1,2,4,8,16")
    p.add_argument("--samples", type=int, default=256)
    p.add_argument("--albedo", type=float, default=0.5)
    p.add_argument("--work", default=None)
    p.add_argument("--blender", default="blender")
    args = p.parse_args()
    work = args.work or tempfile.mkdtemp(prefix="thin-")
    os.makedirs(work, exist_ok=True)
    print("| R mm | t / R | sky | kept | through | sky - kept - through |")
    print("|---|---|---|---|---|---|")
    for radius in [float(r) for r in args.radii.split(",")]:
        ref = {light: luminance(args, work, 20.0, radius, "opaque", light, "top")
               for light in ("uniform", "top")}
        for ratio in [float(r) for r in args.ratios.split(",")]:
            t = ratio * radius
            sky = luminance(args, work, t, radius, "sss", "uniform", "top") / ref["uniform"]
            kept = luminance(args, work, t, radius, "sss", "top", "top") / ref["top"]
            through = luminance(args, work, t, radius, "sss", "top", "bottom") / ref["top"]
            print(f"| {radius:g} | {ratio:g} | {sky:.3f} | {kept:.3f} | {through:.3f} | "
                  f"{sky - kept - through:+.3f} |", flush=True)


if __name__ == "__main__":
    sys.exit(main())
