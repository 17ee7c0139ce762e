#!/usr/bin/python3
"""Can one colour serve both lights? The best blend of the two lights' colours, judged on renders.

  best_colour.py RESULTS.jsonl [--work DIR] [--variant mainmatched]

Issue 11 asks one default colour to pass its criteria under a uniform sky and under light from
above. The engine's colours made for one known light (`--lighting top`, `--lighting uniform`:
run_cases.py's variant `mainmatched`) pass most cases under their own light, and the default
(`mixed`) is one compromise between them. This script asks the renders whether any compromise
of that kind can pass both lights: every colour

  a = 0.5 + alpha (a_top - 0.5) + beta (a_sky - 0.5)

(a_top, a_sky the matched colours as the view sees them, render_print.py --material albedo)
is judged by the image-space print model (image_model.py: the print of colour a looks like the
plain print's render x a / 0.5; against real renders its E correlates at 0.949, and it is
blind to the light thin parts pass). Both E^2 and the amplitude^2 are quadratic in (alpha,
beta), with coefficients measured once per case, light and band as fidelity_measure does:
cross products of the two seeds' high-pass images, so the render noise adds no bias. A grid
over alpha and beta (-1 to 3, step 0.02) then finds, per case, the blend with the smallest
worst E / plain E over both lights and all bands, and whether any blend meets all three of the
issue's criteria under both lights at once.

Why not a free colour per pixel: fitted to one seed's renders it follows their path-tracing
noise (at 128 samples the per-pixel noise is as large as the finest detail), and judged on the
other seed it did worse than the engine's own colours (relief 50 mm, R 1, light from above,
0.5 mm band: E 0.37 against 0.16). Two parameters cannot fit noise.
"""

import argparse
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from fidelity_measure import BANDS_MM, gaussian_blur, high_pass, luminance  # noqa: E402
from image_model import BASE_ALBEDO, albedo_image, case_renders, front_cases, shared_mask  # noqa: E402

LIGHTS = ("top", "uniform")
GRID = np.arange(-1.0, 3.0 + 1e-9, 0.02)


class Quadratic:
    """<r1(c), r2(c)> for residuals r_i(c) = r0_i + sum_k c_k g_ik of the two seeds, summed
    inside the mask: const + lin . c + c^T quad c."""

    def __init__(self, r0, g, inner):
        dot = lambda u, v: float(np.sum(np.where(inner, u * v, 0.0)))  # noqa: E731
        k = len(g[0])
        self.const = dot(r0[0], r0[1])
        self.lin = np.array([dot(g[0][j], r0[1]) + dot(g[1][j], r0[0]) for j in range(k)])
        self.quad = np.array([[0.5 * (dot(g[0][i], g[1][j]) + dot(g[1][i], g[0][j]))
                               for j in range(k)] for i in range(k)])

    def on_grid(self, alpha, beta):
        c = (alpha, beta)
        value = self.const + self.lin[0] * c[0] + self.lin[1] * c[1]
        for i in range(2):
            for j in range(2):
                value = value + self.quad[i, j] * c[i] * c[j]
        return value


def case_quadratics(renders, basis, mm_per_px):
    """Per (light, band): (E^2 and amplitude^2 as Quadratics over (alpha, beta), times the
    reference's squared norm) and that norm."""
    mask, inner = shared_mask(renders)
    out = {}
    for light, (o, x, _) in renders.items():
        ys = [luminance(i["rgba"]) for i in x]
        os_ = [luminance(i["rgba"]) for i in o]
        for band in BANDS_MM:
            s = band / mm_per_px
            hx = [high_pass(y, mask, s) for y in ys]
            ho = [high_pass(y, mask, s) for y in os_]
            g = [[high_pass(y * (b - BASE_ALBEDO) / BASE_ALBEDO, mask, s) for b in basis] for y in ys]
            ref = float(np.sum(np.where(inner, ho[0] * ho[1], 0.0)))
            diff = Quadratic([hx[0] - ho[0], hx[1] - ho[1]], g, inner)
            amp = Quadratic(hx, g, inner)
            out[(light, band)] = (diff, amp, ref)
    return out


def any_colour_bound(renders, mm_per_px, plain_e, lams=np.linspace(0.0025, 0.9975, 399)):
    """Per band: the smallest worst-of-both-lights E / plain E that ANY colour could reach, in
    the image-space model linearised in the colour's detail. With h = hp(a), a print's detail
    is hp(X_L) ~ hp(P_L) + w_L h, w_L = G(P_L) / 0.5 its local brightness per unit colour, so
    light L wants h = u_L = (hp(O_L) - hp(P_L)) / w_L. One h cannot be both: for a weighting
    lam the best h per pixel is the weighted mean of u_top and u_sky, its error under each
    light a fixed share of their difference g = u_sky - u_top, and E^2 a weighted sum of g^2,
    estimated without noise bias from the two seeds' g (fidelity_measure's cross product).
    Sweeping lam gives the best worst ratio. No bound on the colour's range, a free colour
    per pixel and per band: every real colour does at least this badly (up to the
    linearisation)."""
    mask, inner = shared_mask(renders)
    out = {}
    for band in BANDS_MM:
        s = band / mm_per_px
        u, w2, ref, hos = {}, {}, {}, {}
        for light, (o, x, _) in renders.items():
            px = [luminance(i["rgba"]) for i in x]
            po = [luminance(i["rgba"]) for i in o]
            m = mask.astype(np.float64)
            local = gaussian_blur(0.5 * (px[0] + px[1]) * m, s) / np.maximum(gaussian_blur(m, s), 1e-9)
            w = np.maximum(local / BASE_ALBEDO, 1e-6)
            ho = [high_pass(y, mask, s) for y in po]
            hx = [high_pass(y, mask, s) for y in px]
            hos[light] = ho
            u[light] = [(ho[i] - hx[i]) / w for i in range(2)]
            w2[light] = w * w
            ref[light] = float(np.sum(np.where(inner, ho[0] * ho[1], 0.0)))
        g = [u["uniform"][i] - u["top"][i] for i in range(2)]
        gg = np.where(inner, g[0] * g[1], 0.0)
        cross = {L: np.where(inner, 0.5 * (hos[L][0] * g[1] + hos[L][1] * g[0]), 0.0) for L in LIGHTS}
        best, passing = (np.inf, None), 0
        for lam in lams:
            q_t = lam * w2["top"] / ref["top"] / plain_e["top"][band] ** 2
            q_u = (1 - lam) * w2["uniform"] / ref["uniform"] / plain_e["uniform"][band] ** 2
            # hp(X_top) = hp(O_top) + w share_top g, hp(X_sky) = hp(O_sky) - w share_sky g.
            shares = {"top": q_u / (q_t + q_u), "uniform": -q_t / (q_t + q_u)}
            ratio, amp = {}, {}
            for L in LIGHTS:
                w = np.sqrt(w2[L])
                e2 = np.sum(w2[L] * shares[L] ** 2 * gg)
                ratio[L] = np.sqrt(max(e2, 0) / ref[L]) / plain_e[L][band]
                amp[L] = np.sqrt(max(ref[L] + 2 * np.sum(w * shares[L] * cross[L]) + e2, 0) / ref[L])
            worst = max(ratio.values())
            passing += all(ratio[L] <= 0.7 and 0.8 <= amp[L] <= 1.25 for L in LIGHTS)
            if worst < best[0]:
                best = (worst, (lam, ratio["top"], ratio["uniform"], amp["top"], amp["uniform"]))
        best = (best[0], best[1], passing / len(lams))
        out[band] = best
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("results")
    p.add_argument("--work", default="/tmp/countershade-fidelity")
    p.add_argument("--variant", default="mainmatched",
                   help="run_cases.py's variant whose -top and -uniform colours are blended")
    args = p.parse_args()
    cases = front_cases(args.results)
    a_grid, b_grid = np.meshgrid(GRID, GRID, indexing="ij")
    totals = {"any blend passes all": 0, "cases": 0}
    bounds = {}
    print("| mesh | size mm | R mm | best worst E / plain E (alpha, beta) | its amplitudes top; sky | "
          "blends passing gain and no harm | passing all three | of them, the best (alpha, beta) | "
          "matched colours' E, model / real (top, then sky; bands 0.5, 1, 2) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (mesh, size, radius, engine_radius), by_light in sorted(cases.items()):
        if set(by_light) != set(LIGHTS):
            continue
        row = next(iter(by_light["top"].values()))
        renders = {L: case_renders(args.work, dict(row, light=L), "front") for L in LIGHTS}
        tag = f"{mesh}-{size:g}mm-r{engine_radius:.4g}-{args.variant}"
        plies = [os.path.join(args.work, f"{tag}-{L}.ply") for L in LIGHTS]
        if any(i is None for o, x, _ in renders.values() for i in (*o, *x)) or \
                not all(os.path.exists(q) for q in plies):
            print(f"(skipped {mesh} {size:g} mm R {radius:g}: renders or colours missing in {args.work})")
            continue
        basis = [luminance(albedo_image(args.work, q, "front", row["pixels"])[0]) for q in plies]
        quads = case_quadratics(renders, basis, float(renders["top"][0][0]["mm_per_px"]))
        worst = np.zeros_like(a_grid)
        gain_ok = np.ones_like(a_grid, dtype=bool)
        amp_ok = np.ones_like(a_grid, dtype=bool)
        amps = {}
        for (light, band), (diff, amp, ref) in quads.items():
            r = by_light[light][band]
            e = np.sqrt(np.maximum(diff.on_grid(a_grid, b_grid), 0) / ref)
            amps[(light, band)] = np.sqrt(np.maximum(amp.on_grid(a_grid, b_grid), 0) / ref)
            worst = np.maximum(worst, e / r["plain_e"])
            gain_ok &= e <= r["plain_e"] + r["noise_e"]
            if r["plain_e"] > 2 * r["noise_e"]:
                gain_ok &= e <= 0.7 * r["plain_e"]
            amp_ok &= (amps[(light, band)] >= 0.8) & (amps[(light, band)] <= 1.25)
        best = np.unravel_index(np.argmin(worst), worst.shape)
        all_ok = gain_ok & amp_ok
        totals["cases"] += 1
        totals["any blend passes all"] += bool(all_ok.any())
        amp_text = "; ".join(", ".join(f"{amps[(L, b)][best]:.2f}" for b in BANDS_MM) for L in LIGHTS)
        if all_ok.any():
            pick = np.unravel_index(np.argmin(np.where(all_ok, worst, np.inf)), worst.shape)
            pick_text = f"{a_grid[pick]:.2f}, {b_grid[pick]:.2f} (worst ratio {worst[pick]:.2f})"
        else:
            pick_text = "none"
        # The model's check: at (1, 0) and (0, 1) the blend is the matched colour, rendered for
        # real by run_cases.py under its own light.
        anchors = []
        for light, point in (("top", (1.0, 0.0)), ("uniform", (0.0, 1.0))):
            for band in BANDS_MM:
                diff, _, ref = quads[(light, band)]
                real = by_light[light][band]["variants"].get(f"{args.variant}")
                if real is not None:
                    anchors.append((float(np.sqrt(max(diff.on_grid(*point), 0) / ref)), real["e"]))
        check_text = ", ".join(f"{m:.2f}/{r:.2f}" for m, r in anchors)
        plain_e = {L: {b: by_light[L][b]["plain_e"] for b in BANDS_MM} for L in LIGHTS}
        bounds[(mesh, size, radius)] = any_colour_bound(
            renders, float(renders["top"][0][0]["mm_per_px"]), plain_e)
        print(f"| {mesh} | {size:g} | {radius:g} | {worst[best]:.2f} ({a_grid[best]:.2f}, "
              f"{b_grid[best]:.2f}) | {amp_text} | {gain_ok.mean() * 100:.1f} % | "
              f"{all_ok.mean() * 100:.1f} % | {pick_text} | {check_text} |", flush=True)
    print(f"\nCases where some blend passes all three criteria under both lights: "
          f"{totals['any blend passes all']} of {totals['cases']}")
    print("\nAny colour at all (any_colour_bound): the smallest worst E / plain E over both lights, "
          "per band; at that colour each light's ratio and amplitude (top, sky); and the share of "
          "the compromises (lam) passing gain and contrast under both lights\n")
    print("| mesh | size mm | R mm | 0.5 mm band | 1 mm band | 2 mm band |")
    print("|---|---|---|---|---|---|")
    for (mesh, size, radius), per_band in bounds.items():
        print(f"| {mesh} | {size:g} | {radius:g} | " + " | ".join(
            f"{per_band[b][0]:.2f} ({per_band[b][1][1]:.2f}, {per_band[b][1][2]:.2f}; amplitude "
            f"{per_band[b][1][3]:.2f}, {per_band[b][1][4]:.2f}; {per_band[b][2] * 100:.0f} %)"
            for b in BANDS_MM) + " |")


if __name__ == "__main__":
    main()
