#!/usr/bin/python3
"""The print simulator's benchmark: does counter-shading bring a print closer to the opaque look?

  tests/fidelity/run_cases.py --mesh ../shared/meshes/stanford-bunny.obj --name bunny \
      --orient y-up --sizes 30,50,100 --radii 0.5,1,2 --lights top,uniform \
      [--variants "default;matched=--lighting {light};mine=@colours-{size}-{radius}.ply"] [--k 0.25] [--views front,oblique]
      [--pixels 320 --samples 256] [--work DIR] [--json results.json]

For each print height and renderer radius R it runs the engine (build/cli/countershade) with
its scattering radius set to k x R (the knife-edge correspondence, tests/fidelity/knife_edge.py),
once per variant (and per light for a variant whose flags name {light}: colours made for the
light the print is seen in), and renders with Blender (render_print.py): the opaque reference (albedo 0.5,
Lambertian), the plain print (albedo 0.5, random-walk scattering of radius R) with two seeds,
and each variant's print, each of them twice with different seeds. It prints, per light and band,
E and the amplitude ratio for the plain print and each variant, estimated without the render
noise's bias from the two seeds (fidelity_measure.py), and the noise E: the largest standard
error of those estimates. Renders are cached in --work by their parameters.
"""

import argparse
import json
import os
import shlex
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
from fidelity_measure import BANDS_MM, Comparison  # noqa: E402


def parse_variants(text):
    variants = []
    for item in text.split(";") if ";" in text else text.split(","):
        name, _, flags = item.partition("=")
        variants.append((name.strip(), shlex.split(flags)))
    return variants


class Simulator:
    def __init__(self, args):
        self.args = args
        self.work = args.work
        os.makedirs(self.work, exist_ok=True)

    def run(self, command):
        result = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if result.returncode != 0:
            raise SystemExit(f"failed ({result.returncode}): {shlex.join(command)}\n{result.stdout}")

    def engine(self, size_mm, engine_radius_mm, variant, flags, light):
        if flags and flags[0].startswith("@"):  # a coloured PLY made elsewhere, same geometry
            path = flags[0][1:].format(size=f"{size_mm:g}", radius=f"{engine_radius_mm:.4g}")
            return path, ["(file)", path]
        if any("{light}" in f for f in flags):  # colours made for the light of the render
            flags = [f.replace("{light}", light) for f in flags]
            variant = f"{variant}-{light}"
        out = os.path.join(self.work, f"{self.args.name}-{size_mm:g}mm-r{engine_radius_mm:.4g}-{variant}.ply")
        command = [self.args.engine, "enhance", self.args.mesh, "-o", out, "--height-mm",
                   f"{size_mm:g}", "--orient", self.args.orient, "--radius-mm",
                   f"{engine_radius_mm:.4g}", "--quiet", *flags]
        if not os.path.exists(out):
            self.run(command)
        return out, command

    def render(self, mesh, tag, material, radius, light, view, seed=1, albedo=None):
        out = os.path.join(self.work, f"{tag}-{material}-R{radius:g}-{light}-{view}-s{seed}-"
                           f"{self.args.pixels}px-{self.args.samples}spp.npz")
        if not os.path.exists(out):
            command = [self.args.blender, "-b", "--factory-startup", "-P",
                       os.path.join(HERE, "render_print.py"), "--", "--mesh", mesh, "--out", out,
                       "--material", material, "--radius-mm", f"{radius:g}", "--light", light,
                       "--view", view, "--pixels", str(self.args.pixels), "--samples",
                       str(self.args.samples), "--seed", str(seed)]
            if albedo is not None:
                command += ["--albedo", str(albedo)]
            self.run(command)
        return dict(np.load(out))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--mesh", required=True)
    p.add_argument("--name", required=True)
    p.add_argument("--orient", default="keep")
    p.add_argument("--sizes", default="30,50,100")
    p.add_argument("--radii", default="0.5,1,2")
    p.add_argument("--lights", default="top,uniform")
    p.add_argument("--views", default="front")
    p.add_argument("--variants", default="default")
    p.add_argument("--k", type=float, default=0.25, help="engine radius_mm = k x renderer R")
    p.add_argument("--pixels", type=int, default=256)
    p.add_argument("--samples", type=int, default=128)
    p.add_argument("--engine", default=os.path.join(ROOT, "build", "cli", "countershade"))
    p.add_argument("--blender", default="blender")
    p.add_argument("--work", default="/tmp/countershade-fidelity")
    p.add_argument("--json", default=None, help="append one JSON line per case to this file")
    args = p.parse_args()
    sim = Simulator(args)
    variants = parse_variants(args.variants)
    views = args.views.split(",")
    print(f"mesh {args.name} ({args.mesh}), views {args.views}, {args.pixels} px, "
          f"{args.samples} samples, engine radius = {args.k:g} R")
    print("| size mm | R mm | light | band mm | noise E | E plain | " +
          " | ".join(f"E {v}" for v, _ in variants) + " | amplitude plain | " +
          " | ".join(f"amplitude {v}" for v, _ in variants) + " |")
    print("|" + "---|" * (5 + 2 * len(variants) + 2))
    commands = {}
    for size in [float(s) for s in args.sizes.split(",")]:
        for radius in [float(r) for r in args.radii.split(",")]:
            engine_radius = args.k * radius
            tag = f"{args.name}-{size:g}mm"
            for light in args.lights.split(","):
                meshes = {}
                for variant, flags in variants:
                    meshes[variant], commands[(size, radius, variant)] = sim.engine(
                        size, engine_radius, variant, flags, light)
                geometry = next(iter(meshes.values()))
                plain = Comparison()
                enhanced = {v: Comparison() for v, _ in variants}
                for view in views:
                    o = [sim.render(geometry, tag, "opaque", 0, light, view, seed, albedo=0.5)
                         for seed in (1, 2)]
                    x = [sim.render(geometry, tag, "sss", radius, light, view, seed, albedo=0.5)
                         for seed in (1, 2)]
                    mm = float(o[0]["mm_per_px"])
                    plain.add([i["rgba"] for i in x], [i["rgba"] for i in o], mm)
                    for variant, _ in variants:
                        vtag = os.path.splitext(os.path.basename(meshes[variant]))[0]
                        xv = [sim.render(meshes[variant], vtag, "sss", radius, light, view, seed)
                              for seed in (1, 2)]
                        enhanced[variant].add([i["rgba"] for i in xv], [i["rgba"] for i in o], mm)
                for band in BANDS_MM:
                    # Noise E: the largest standard error of the E figures in this row.
                    noise_e = max([plain.error_se(band)] +
                                  [enhanced[v].error_se(band) for v, _ in variants])
                    row = {"mesh": args.name, "size_mm": size, "radius_mm": radius,
                           "engine_radius_mm": engine_radius, "light": light, "band_mm": band,
                           "views": views, "pixels": args.pixels, "samples": args.samples,
                           "noise_e": noise_e, "seed_noise_e": plain.seed_noise(band),
                           "plain_e": plain.error(band), "plain_amplitude": plain.amplitude(band),
                           "variants": {v: {"e": enhanced[v].error(band),
                                            "amplitude": enhanced[v].amplitude(band),
                                            "command": shlex.join(commands[(size, radius, v)])}
                                        for v, _ in variants}}
                    print(f"| {size:g} | {radius:g} | {light} | {band:g} | {noise_e:.3f} | "
                          f"{row['plain_e']:.3f} | " +
                          " | ".join(f"{row['variants'][v]['e']:.3f}" for v, _ in variants) +
                          f" | {row['plain_amplitude']:.2f} | " +
                          " | ".join(f"{row['variants'][v]['amplitude']:.2f}" for v, _ in variants) +
                          " |", flush=True)
                    if args.json:
                        with open(args.json, "a") as f:
                            f.write(json.dumps(row) + "\n")


if __name__ == "__main__":
    main()
