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
  image_model.py bound RESULTS.jsonl
      per case, the best E any colour could reach under each light alone and under both
      lights with one colour (the least-squares albedo image, in the model).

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
from fidelity_measure import BANDS_MM, Comparison, gaussian_blur, high_pass, luminance, object_mask  # noqa: E402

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


def best_albedo(plains, opaques, masks, mm_per_px, band_mm):
    """The one albedo image in [0, 1] (per pixel, over the shared mask) that minimises the sum
    over lights of ||hp(A X_L / a0) - hp(O_L)||^2 / ||hp(O_L)||^2 (L-BFGS-B on the model).
    Each X_L, O_L is a luminance image (the mean of two seeds)."""
    from scipy.ndimage import gaussian_filter
    from scipy.optimize import minimize

    sigma = band_mm / mm_per_px
    mask = np.logical_and.reduce(masks)
    m = mask.astype(np.float64)

    def blur(y):
        return gaussian_filter(y, sigma, mode="constant", truncate=4.0)

    norm = np.maximum(blur(m), 1e-9)

    def hp(y):
        return (y - blur(y * m) / norm) * m

    def hp_adjoint(r):
        return m * r - m * blur(m * r / norm)

    targets = [hp(o) for o in opaques]
    weights = [1.0 / max(np.sum(t ** 2), 1e-12) for t in targets]
    scaled = [x / BASE_ALBEDO for x in plains]

    def objective(flat):
        a = flat.reshape(mask.shape)
        f, g = 0.0, np.zeros_like(a)
        for w, x, t in zip(weights, scaled, targets):
            r = hp(a * x) - t
            f += w * np.sum(r ** 2)
            g += 2 * w * hp_adjoint(r) * x
        return f, (g * m).ravel()

    start = np.full(mask.size, BASE_ALBEDO)
    result = minimize(objective, start, jac=True, method="L-BFGS-B",
                      bounds=[(0.0, 1.0)] * mask.size, options={"maxiter": 400})
    a = result.x.reshape(mask.shape)
    a[~mask] = BASE_ALBEDO
    return a


def bound(args):
    rows = [json.loads(line) for line in open(args.results)]
    by_case = {}
    for row in rows:
        by_case.setdefault((row["mesh"], row["size_mm"], row["radius_mm"]), {}).setdefault(
            row["band_mm"], {})[row["light"]] = row
    print("| mesh | size | R | band | E plain top / uniform | best top alone | best uniform alone | "
          "best both: top / uniform |")
    print("|---|---|---|---|---|---|---|---|")
    for (mesh, size, R), bands in sorted(by_case.items()):
        for band, lights in sorted(bands.items()):
            if band != args.band or set(lights) != {"top", "uniform"}:
                continue
            imgs = {}
            for light, row in lights.items():
                o, x, _ = case_renders(args.work, row, "front")
                imgs[light] = (o, x, float(o[0]["mm_per_px"]))
            lum = {L: (0.5 * (luminance(x[0]["rgba"]) + luminance(x[1]["rgba"])),
                       0.5 * (luminance(o[0]["rgba"]) + luminance(o[1]["rgba"])),
                       object_mask(o[0]["rgba"]) & object_mask(x[0]["rgba"]), mm)
                   for L, (o, x, mm) in imgs.items()}
            mm = lum["top"][3]

            def judged(a):
                out = []
                for L in ("top", "uniform"):
                    o, x, _ = imgs[L]
                    c = Comparison()
                    c.add([predicted_print(i["rgba"], a[..., None]) for i in x], [i["rgba"] for i in o], mm)
                    out.append(c.error(band))
                return out

            solo = {}
            for L in ("top", "uniform"):
                xl, ol, ml, _ = lum[L]
                solo[L] = judged(best_albedo([xl], [ol], [ml], mm, band))[0 if L == "top" else 1]
            both = judged(best_albedo([lum[L][0] for L in lum], [lum[L][1] for L in lum],
                                      [lum[L][2] for L in lum], mm, band))
            print(f"| {mesh} | {size:g} | {R:g} | {band:g} | {lights['top']['plain_e']:.3f} / "
                  f"{lights['uniform']['plain_e']:.3f} | {solo['top']:.3f} | {solo['uniform']:.3f} | "
                  f"{both[0]:.3f} / {both[1]:.3f} |", flush=True)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("check")
    c.add_argument("results")
    c.add_argument("--variant", default="default")
    b = sub.add_parser("bound")
    b.add_argument("results")
    b.add_argument("--band", type=float, default=1.0)
    for s in (c, b):
        s.add_argument("--work", default="/tmp/countershade-fidelity")
    args = p.parse_args()
    {"check": check, "bound": bound}[args.command](args)


if __name__ == "__main__":
    main()
