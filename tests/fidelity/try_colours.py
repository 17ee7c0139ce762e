#!/usr/bin/python3
"""Colour rules tried fast: per-vertex formulas judged by the image-space print model.

  try_colours.py RESULTS.jsonl --variants joint1,joint4 [--work DIR]

For every case of RESULTS.jsonl (run_matrix.sh's output) it runs the engine once per light
(uniform and top) with --fields, computes each variant's colours from those fields in numpy,
renders only their albedo image (render_print.py --material albedo, seconds), and predicts the
print under both lights as plain render x albedo / 0.5 (image_model.py; against 162 real
renders its E correlates at 0.949, median error 6.5 %). It prints, per variant, the three
criteria of issue 11 as summarise.py does for real renders. A variant that looks good here is
then rendered for real with run_matrix.sh; nothing here is a result by itself.
"""

import argparse
import json
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
from fidelity_measure import BANDS_MM, Comparison  # noqa: E402
from image_model import albedo_image, case_renders, predicted_print  # noqa: E402
from ply_io import PlyMesh, read_ply, write_ply  # noqa: E402

C = 0.5
SHARED = os.environ.get("SHARED", os.path.join(os.path.dirname(ROOT), "shared"))


def source_of(mesh, work):
    if mesh == "bunny":
        return os.path.join(SHARED, "meshes", "stanford-bunny.obj"), "y-up"
    return os.path.join(work, "meshes", f"{mesh}.ply"), "keep"


def fields(work, engine, mesh, size, engine_radius, light,
           extra=("--thin-light", "on", "--glow-gain", "1")):
    """The engine's fields for one case and light. The glow is asked at the slabs' fit
    (--glow-gain 1, whatever the light's default), so that a variant's glow gain G is a multiple
    of that fit under either light."""
    lab = os.path.join(work, "lab")
    os.makedirs(lab, exist_ok=True)
    tag = f"{mesh}-{size:g}mm-r{engine_radius:.4g}-{light}" + "".join(extra).replace(" ", "")
    out = os.path.join(lab, f"{tag}-fields.ply")
    if not os.path.exists(out):
        path, orient = source_of(mesh, work)
        subprocess.run([engine, "enhance", path, "-o", os.path.join(lab, f"{tag}.ply"),
                        "--height-mm", f"{size:g}", "--orient", orient, "--radius-mm",
                        f"{engine_radius:.4g}", "--lighting", light, "--quiet", "--fields", out,
                        *extra], check=True)
    return read_ply(out)


def shown(f, glow=1.0, thin=0.0):
    """What the print shows per unit albedo: blurred (1 + glow x the glow) + thin x the thin
    light (engine/shading/thin_light.h; the fields are made with --thin-light on)."""
    return f.fields["blurred"] * (1 + glow * f.fields["glow"]) + thin * f.fields["thin"]


def joint(fu, ft, w_uniform=1.0, w_top=1.0, glow_uniform=1.0, glow_top=1.0, dark=0.25,
          strength=1.0, thin=0.0):
    """a = c (sum_L w_L P_L t_L + mu) / (sum_L w_L P_L^2 + mu): one colour for both lights.
    Each light's print P_L = blurred_L (1 + g_L glow) (+ thin light) and target t_L are divided
    by P_L's mean, so the weights weigh relative errors; mu = dark^2 x the sum of the weights."""
    num, den, total = 0.0, 0.0, 0.0
    for f, w, g in ((fu, w_uniform, glow_uniform), (ft, w_top, glow_top)):
        if w == 0:
            continue
        p = np.maximum(shown(f, g, thin), 0)
        t = p + strength * (f.fields["ao"] - p)
        scale = np.mean(p)
        p, t = p / scale, t / scale
        num, den, total = num + w * p * t, den + w * p * p, total + w
    mu = dark ** 2 * total
    return np.clip(C * (num + mu) / (den + mu), 0, 1)


def restored(f, share):
    """The occlusion a colour restores with `share` of the difference: blurred + share (ao -
    blurred), ao itself at 1 (engine/shading/counter_shading.h, restored_occlusion)."""
    if share == 1.0:
        return f.fields["ao"]
    return f.fields["blurred"] + share * (f.fields["ao"] - f.fields["blurred"])


def mixed_sky(fu, ft, top_share, glow=1.0, dark=0.25, thin=0.0, sky_glow=None,
              occlusion_share=(1.0, 1.0)):
    """One sky of both kinds: accessibility (1 - s) ao_uniform + s ao_top (each 1 for an open
    surface facing up), then the optimised amplitude for that one light. sky_glow: the glow's
    gain for the uniform sky's share alone (glow for the share from above). occlusion_share
    (sky, top): the share of each light's occlusion difference the target keeps, the glow
    corrected in full (model_terms.py: the renders ask for about 0.5 under the sky and 0.7
    to 1 from above, on the bunny and the relief)."""
    ao = (1 - top_share) * restored(fu, occlusion_share[0]) + \
        top_share * restored(ft, occlusion_share[1])
    sky_glow = glow if sky_glow is None else sky_glow
    p = np.maximum((1 - top_share) * shown(fu, sky_glow, thin) + top_share * shown(ft, glow, thin),
                   0)
    mu = (dark * np.mean(p)) ** 2
    return np.clip(C * (p * ao + mu) / (p * p + mu), 0, 1)


VARIANTS = {
    "k1top": lambda fu, ft: mixed_sky(fu, ft, 1.0, occlusion_share=(1.0, 1.0)),
    "k1uniform": lambda fu, ft: mixed_sky(fu, ft, 0.0, occlusion_share=(1.0, 1.0)),
    "k1mix50": lambda fu, ft: mixed_sky(fu, ft, 0.5, occlusion_share=(1.0, 1.0)),
    "k08top": lambda fu, ft: mixed_sky(fu, ft, 1.0, occlusion_share=(0.5, 0.8)),
    "k05uniform": lambda fu, ft: mixed_sky(fu, ft, 0.0, occlusion_share=(0.5, 0.8)),
    "kmix50": lambda fu, ft: mixed_sky(fu, ft, 0.5, occlusion_share=(0.5, 0.8)),
    "kmix33": lambda fu, ft: mixed_sky(fu, ft, 1 / 3, occlusion_share=(0.5, 0.8)),
    "kmix67": lambda fu, ft: mixed_sky(fu, ft, 2 / 3, occlusion_share=(0.5, 0.8)),
    "mix33": lambda fu, ft: mixed_sky(fu, ft, 1 / 3),
    "mix50": lambda fu, ft: mixed_sky(fu, ft, 0.5),
    "mix67": lambda fu, ft: mixed_sky(fu, ft, 2 / 3),
    "mix50g15": lambda fu, ft: mixed_sky(fu, ft, 0.5, glow=1.5),
    "mix50t": lambda fu, ft: mixed_sky(fu, ft, 0.5, thin=1.0),
    "mix50ts15": lambda fu, ft: mixed_sky(fu, ft, 0.5, thin=1.0, sky_glow=1.5),
    "mix50ts2": lambda fu, ft: mixed_sky(fu, ft, 0.5, thin=1.0, sky_glow=2.0),
    "uniformt": lambda fu, ft: joint(fu, ft, w_top=0.0, thin=1.0),
    "uniformtg15": lambda fu, ft: joint(fu, ft, w_top=0.0, thin=1.0, glow_uniform=1.5),
    "uniformtg2": lambda fu, ft: joint(fu, ft, w_top=0.0, thin=1.0, glow_uniform=2.0),
    "topt": lambda fu, ft: joint(fu, ft, w_uniform=0.0, thin=1.0),
    "uniform": lambda fu, ft: joint(fu, ft, w_top=0.0),
    "top": lambda fu, ft: joint(fu, ft, w_uniform=0.0),
    "joint1": lambda fu, ft: joint(fu, ft, w_uniform=1.0),
    "joint2": lambda fu, ft: joint(fu, ft, w_uniform=2.0),
    "joint4": lambda fu, ft: joint(fu, ft, w_uniform=4.0),
    "uniformg15": lambda fu, ft: joint(fu, ft, w_top=0.0, glow_uniform=1.5),
    "uniformg2": lambda fu, ft: joint(fu, ft, w_top=0.0, glow_uniform=2.0),
    "uniformg25": lambda fu, ft: joint(fu, ft, w_top=0.0, glow_uniform=2.5),
    "uniformg3": lambda fu, ft: joint(fu, ft, w_top=0.0, glow_uniform=3.0),
    "joint2g15": lambda fu, ft: joint(fu, ft, w_uniform=2.0, glow_uniform=1.5),
    "joint4g15": lambda fu, ft: joint(fu, ft, w_uniform=4.0, glow_uniform=1.5),
    "joint2g2": lambda fu, ft: joint(fu, ft, w_uniform=2.0, glow_uniform=2.0),
    "joint4g2": lambda fu, ft: joint(fu, ft, w_uniform=4.0, glow_uniform=2.0),
}


def variant(name):
    """A named rule of VARIANTS, or a point of the mixed family written
    `mix:S:KSKY:KTOP[:G]`: mixed_sky with top share S and occlusion shares (KSKY, KTOP), e.g.
    `mix:0.5:0.5:2` restores half the sky's occlusion difference and all of the top's (each
    enters the mixed light at its share, so KTOP = 1 / S restores it in full); G, if given, is
    the glow's gain (1 = the engine's)."""
    if name.startswith("mix:"):
        top, sky_share, top_share, *glow = (float(x) for x in name.split(":")[1:])
        gain = glow[0] if glow else 1.0
        return lambda fu, ft: mixed_sky(fu, ft, top, glow=gain,
                                        occlusion_share=(sky_share, top_share))
    return VARIANTS[name]


def judge(work, row_by_light, colour_ply):
    out = {}
    for light, rows in row_by_light.items():
        row = rows[0]
        comp = Comparison()
        for view in row["views"]:
            o, x, _ = case_renders(work, row, view)
            a, _ = albedo_image(work, colour_ply, view, row["pixels"])
            comp.add([predicted_print(i["rgba"], a) for i in x], [i["rgba"] for i in o],
                     float(o[0]["mm_per_px"]))
        for r in rows:
            out[(light, r["band_mm"])] = (comp.error(r["band_mm"]), comp.amplitude(r["band_mm"]), r)
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("results")
    p.add_argument("--variants", default=",".join(VARIANTS))
    p.add_argument("--work", default="/tmp/countershade-fidelity")
    p.add_argument("--engine", default=os.path.join(ROOT, "build", "cli", "countershade"))
    p.add_argument("--verbose", action="store_true")
    p.add_argument("--lights", default="top,uniform", help="judge under these lights only")
    args = p.parse_args()
    rows = [json.loads(line) for line in open(args.results)]
    cases = {}
    for r in rows:
        cases.setdefault((r["mesh"], r["size_mm"], r["radius_mm"], r["engine_radius_mm"]), {}) \
            .setdefault(r["light"], []).append(r)
    lights = args.lights.split(",")
    cases = {k: {L: v for L, v in by.items() if L in lights} for k, by in cases.items()}
    tally = {v: {"gain": [0, 0], "harm": [0, 0], "amp": [0, 0], "ratios": [], "amps": []}
             for v in args.variants.split(",")}
    for (mesh, size, R, er), by_light in sorted(cases.items()):
        fu = fields(args.work, args.engine, mesh, size, er, "uniform")
        ft = fields(args.work, args.engine, mesh, size, er, "top")
        for v in tally:
            colours = variant(v)(fu, ft)
            ply = os.path.join(args.work, "lab",
                               f"{mesh}-{size:g}mm-r{er:.4g}-{v.replace(':', '_')}.ply")
            if not os.path.exists(ply):
                write_ply(ply, PlyMesh(fu.positions, fu.faces, np.repeat(colours[:, None], 3, 1)))
            for (light, band), (e, amp, r) in sorted(judge(args.work, by_light, ply).items()):
                t = tally[v]
                if r["plain_e"] > 2 * r["noise_e"]:
                    t["gain"][1] += 1
                    t["gain"][0] += e <= 0.7 * r["plain_e"]
                t["harm"][1] += 1
                t["harm"][0] += e <= r["plain_e"] + r["noise_e"]
                t["amp"][1] += 1
                t["amp"][0] += 0.8 <= amp <= 1.25
                t["ratios"].append(e / r["plain_e"])
                t["amps"].append(amp)
                if args.verbose:
                    print(f"{v:10s} {mesh:8s} {size:4g} {R:4g} {light:8s} {band:4g} "
                          f"E {r['plain_e']:.3f} -> {e:.3f} ({e / r['plain_e']:.2f}) amplitude "
                          f"{r['plain_amplitude']:.2f} -> {amp:.2f}", flush=True)
        print(f"after {mesh} {size:g} mm R {R:g}: " + "; ".join(
            f"{v} gain {t['gain'][0]}/{t['gain'][1]} harm {t['harm'][0]}/{t['harm'][1]} "
            f"amp {t['amp'][0]}/{t['amp'][1]}" for v, t in tally.items()), flush=True)
    print("\n| variant | gain <= 0.7 | no harm | amplitude 0.8-1.25 | worst E ratio | amplitude range |")
    print("|---|---|---|---|---|---|")
    for v, t in tally.items():
        print(f"| {v} | {t['gain'][0]}/{t['gain'][1]} | {t['harm'][0]}/{t['harm'][1]} | "
              f"{t['amp'][0]}/{t['amp'][1]} | {max(t['ratios']):.2f} | "
              f"{min(t['amps']):.2f}-{max(t['amps']):.2f} |")


if __name__ == "__main__":
    main()
