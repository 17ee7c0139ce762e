#!/usr/bin/python3
"""Which of the engine's terms the renders ask for, and how strongly.

  model_terms.py RESULTS.jsonl [--work DIR]

The engine's colour for one light is, away from its darkest places, a = 0.5 ao / (blurred
(1 + glow)): occlusion over what the print shows (engine/shading/counter_shading.h). In logs,
log(a / 0.5) = 1 log ao - 1 log blurred - 1 log(1 + glow). What do the renders want instead?
With the image-space print model (image_model.py) linearised in the colour's detail, the
detail a colour adds to a print is hp(X) - hp(P) ~ G(P) hp(a / 0.5), so the detail the opaque
object has and the plain print lacks, y = hp(O) - hp(P), is regressed on
x_k = G(P) hp(log F_k) for the engine's fields F_k (ao, blurred, 1 + glow, each made for the
render's light and seen by the view, render_print.py --material albedo), by least squares
inside the silhouette, per case, light and band. Coefficients (+1, -1, -1) mean the engine's
model is what the renders want; a glow coefficient of -2 would mean the renders' convex parts
glow twice as much as the model says. The render noise is in y alone, independent of the x_k,
so it does not bias the coefficients; `explained` is the share of y's squared norm the fit
removes (noise-unbiased, from the two seeds).

The fields come from `countershade enhance --fields` (try_colours.py's cache in WORK/lab; made
when missing, with the thin light on, which changes no field used here).
"""

import argparse
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from fidelity_measure import BANDS_MM, erode, gaussian_blur, high_pass, luminance, object_mask  # noqa: E402
from image_model import case_renders, front_cases  # noqa: E402
from ply_io import PlyMesh, write_ply  # noqa: E402
from try_colours import fields  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(HERE))
LIGHTS = ("top", "uniform")
TERMS = ("ao", "blurred", "1 + glow")


def field_image(work, f, values, name, pixels, blender="blender"):
    """A per-vertex field as the front view sees it, at 16-bit precision: its range mapped to
    [0, 1], the top 8 bits in red and the next 8 in green (colours interpolate linearly, so
    red + green / 255 does too)."""
    out = os.path.join(work, "lab", f"{name}-field-front-{pixels}px.npz")
    if not os.path.exists(out):
        lo, hi = float(values.min()), float(values.max())
        q = (values - lo) / max(hi - lo, 1e-12) * 255.0
        coarse = np.floor(q)
        colours = np.stack([coarse / 255.0, q - coarse, np.zeros_like(q)], axis=1)
        ply = os.path.join(work, "lab", f"{name}-field.ply")
        write_ply(ply, PlyMesh(f.positions, f.faces, colours))
        subprocess.run([blender, "-b", "--factory-startup", "-P", os.path.join(HERE, "render_print.py"),
                        "--", "--mesh", ply, "--out", out + ".tmp.npz", "--material", "albedo",
                        "--light", "uniform", "--view", "front", "--pixels", str(pixels),
                        "--samples", "16", "--seed", "1"],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        rgba = np.load(out + ".tmp.npz")["rgba"]
        alpha = np.maximum(rgba[..., 3], 1e-6)
        q_image = (rgba[..., 0] / alpha * 255.0 + rgba[..., 1] / alpha) / 255.0
        np.savez(out, value=lo + q_image * (hi - lo), alpha=rgba[..., 3])
        os.remove(out + ".tmp.npz")
    data = np.load(out)
    return data["value"]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("results")
    p.add_argument("--work", default="/tmp/countershade-fidelity")
    p.add_argument("--engine", default=os.path.join(ROOT, "build", "cli", "countershade"))
    args = p.parse_args()
    cases = front_cases(args.results)
    print("| mesh | size mm | R mm | light | band mm | ao | blurred | 1 + glow | explained |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (mesh, size, radius, engine_radius), by_light in sorted(cases.items()):
        for light in LIGHTS:
            if light not in by_light:
                continue
            row = next(iter(by_light[light].values()))
            o, x, _ = case_renders(args.work, row, "front")
            if any(i is None for i in (*o, *x)):
                continue
            f = fields(args.work, args.engine, mesh, size, engine_radius, light)
            tag = f"{mesh}-{size:g}mm-r{engine_radius:.4g}-{light}"
            values = {"ao": f.fields["ao"], "blurred": f.fields["blurred"],
                      "1 + glow": 1.0 + f.fields["glow"]}
            logs = {k: np.log(np.maximum(field_image(args.work, f, np.maximum(v, 1e-3),
                                                     f"{tag}-{k.replace(' ', '').replace('+', 'p')}",
                                                     row["pixels"]), 1e-3))
                    for k, v in values.items()}
            mask = object_mask(o[0]["rgba"]) & object_mask(x[0]["rgba"])
            mask &= object_mask(o[1]["rgba"]) & object_mask(x[1]["rgba"])
            inner = erode(mask, 3)
            mm_per_px = float(o[0]["mm_per_px"])
            m = mask.astype(np.float64)
            for band in BANDS_MM:
                s = band / mm_per_px
                ps = [luminance(i["rgba"]) for i in x]
                brightness = gaussian_blur(0.5 * (ps[0] + ps[1]) * m, s) / np.maximum(gaussian_blur(m, s), 1e-9)
                ys = [high_pass(luminance(o[i]["rgba"]), mask, s) - high_pass(ps[i], mask, s)
                      for i in range(2)]
                xs = np.stack([(brightness * high_pass(logs[k], mask, s))[inner] for k in TERMS], axis=1)
                y_mean = 0.5 * (ys[0] + ys[1])[inner]
                coef, *_ = np.linalg.lstsq(xs, y_mean, rcond=None)
                fit = xs @ coef
                y1, y2 = ys[0][inner], ys[1][inner]
                total = float(np.sum(y1 * y2))
                left = float(np.sum((y1 - fit) * (y2 - fit)))
                print(f"| {mesh} | {size:g} | {radius:g} | {light} | {band:g} | "
                      + " | ".join(f"{c:+.2f}" for c in coef)
                      + f" | {(1 - left / total) * 100:.0f} % |", flush=True)


if __name__ == "__main__":
    main()
