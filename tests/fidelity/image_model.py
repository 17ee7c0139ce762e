#!/usr/bin/python3
"""The image-space print model: a coloured print's render from the plain print's render.

The renderer's colour acts where light leaves the material (an albedo edge stays sharp,
knife_edge.py), so a print of albedo a(x) should look like the plain print (albedo a0
everywhere) times a(x) / a0, pixel by pixel:  X_a ~ X_plain x A / a0, with A the colour as the
view sees it (render_print.py --material albedo, a few seconds instead of minutes). That is
not exact: the random walk's absorption follows the colour of the point where it starts, so
dark places scatter a little less far. This script measures how well it holds against real
renders, and then uses it as a fast judge of colours without rendering their prints:

  image_model.py check RESULTS.jsonl [--variant default]
      E and amplitude of each variant's real renders against the model's prediction.

Renders come from the run_cases.py cache in --work; albedo images are cached there too.
"""

import argparse
import json
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from fidelity_measure import BANDS_MM, Comparison, erode, object_mask  # noqa: E402

BASE_ALBEDO = 0.5


def cached(work, name):
    path = os.path.join(work, name)
    return dict(np.load(path)) if os.path.exists(path) else None


def render_name(tag, material, radius, light, view, seed, pixels, samples):
    return f"{tag}-{material}-R{radius:g}-{light}-{view}-s{seed}-{pixels}px-{samples}spp.npz"


def albedo_image(work, ply, view, pixels, blender="blender"):
    """The print's colour as the view sees it: straight (not premultiplied) RGB and alpha."""
    tag = os.path.splitext(os.path.basename(ply))[0]
    out = os.path.join(work, f"{tag}-albedo-{view}-{pixels}px.npz")
    if not os.path.exists(out):
        subprocess.run([blender, "-b", "--factory-startup", "-P",
                        os.path.join(HERE, "render_print.py"), "--", "--mesh", ply, "--out", out,
                        "--material", "albedo", "--light", "uniform", "--view", view,
                        "--pixels", str(pixels), "--samples", "16", "--seed", "1"],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rgba = np.load(out)["rgba"]
    alpha = rgba[..., 3:4]
    return rgba[..., :3] / np.maximum(alpha, 1e-6), rgba[..., 3]


def predicted_print(plain_rgba, albedo_rgb):
    out = plain_rgba.copy()
    out[..., :3] = plain_rgba[..., :3] * albedo_rgb / BASE_ALBEDO
    return out


def case_renders(work, row, view, variant=None):
    tag = f"{row['mesh']}-{row['size_mm']:g}mm"
    px, spp, R, light = row["pixels"], row["samples"], row["radius_mm"], row["light"]
    o = [cached(work, render_name(tag, "opaque", 0, light, view, s, px, spp)) for s in (1, 2)]
    x = [cached(work, render_name(tag, "sss", R, light, view, s, px, spp)) for s in (1, 2)]
    v = None
    if variant is not None:
        vtag = f"{tag}-r{row['engine_radius_mm']:.4g}-{variant}"
        v = [cached(work, render_name(vtag, "sss", R, light, view, s, px, spp)) for s in (1, 2)]
    return o, x, v


def front_cases(results_path):
    """run_cases.py's JSON lines of the front view, grouped:
    (mesh, size_mm, radius_mm, engine_radius_mm) -> light -> band_mm -> row."""
    cases = {}
    for line in open(results_path):
        r = json.loads(line)
        if r["views"] == ["front"]:
            cases.setdefault((r["mesh"], r["size_mm"], r["radius_mm"], r["engine_radius_mm"]),
                             {}).setdefault(r["light"], {})[r["band_mm"]] = r
    return cases


def shared_mask(renders):
    """The pixels every render of a case covers (renders: light -> (opaque seeds, plain seeds,
    _), as case_renders returns), and those inside it by 2 px."""
    mask = None
    for o, x, _ in renders.values():
        for i in (*o, *x):
            covered = object_mask(i["rgba"])
            mask = covered if mask is None else mask & covered
    return mask, erode(mask, 2)


def check(args):
    rows = [json.loads(line) for line in open(args.results)]
    print("| mesh | size | R | light | band | E real | E model | amplitude real | amplitude model |")
    print("|---|---|---|---|---|---|---|---|---|")
    pairs = []
    seen = set()
    for row in rows:
        key = (row["mesh"], row["size_mm"], row["radius_mm"], row["light"])
        if key in seen or args.variant not in row["variants"]:
            continue
        seen.add(key)
        real, model = Comparison(), Comparison()
        for view in row["views"]:
            o, x, v = case_renders(args.work, row, view, args.variant)
            if None in o or None in x or v is None or None in v:
                break
            ply = os.path.join(args.work, f"{row['mesh']}-{row['size_mm']:g}mm-r"
                               f"{row['engine_radius_mm']:.4g}-{args.variant}.ply")
            a, _ = albedo_image(args.work, ply, view, row["pixels"])
            mm = float(o[0]["mm_per_px"])
            real.add([i["rgba"] for i in v], [i["rgba"] for i in o], mm)
            model.add([predicted_print(i["rgba"], a) for i in x], [i["rgba"] for i in o], mm)
        else:
            for band in BANDS_MM:
                er, em = real.error(band), model.error(band)
                ar, am = real.amplitude(band), model.amplitude(band)
                pairs.append((er, em, ar, am))
                print(f"| {key[0]} | {key[1]:g} | {key[2]:g} | {key[3]} | {band:g} | {er:.3f} | "
                      f"{em:.3f} | {ar:.2f} | {am:.2f} |", flush=True)
    p = np.array(pairs)
    if len(p):
        print(f"\n{len(p)} band-cases: correlation of E {np.corrcoef(p[:, 0], p[:, 1])[0, 1]:.3f}, "
              f"median |E model / E real - 1| {np.median(np.abs(p[:, 1] / p[:, 0] - 1)):.3f}; "
              f"amplitude correlation {np.corrcoef(p[:, 2], p[:, 3])[0, 1]:.3f}, median |ratio - 1| "
              f"{np.median(np.abs(p[:, 3] / p[:, 2] - 1)):.3f}")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("check")
    c.add_argument("results")
    c.add_argument("--variant", default="default")
    c.add_argument("--work", default="/tmp/countershade-fidelity")
    args = p.parse_args()
    check(args)


if __name__ == "__main__":
    main()
