#!/usr/bin/python3
"""Validates the engine's fast print model (the report's detail score) against the renderer:
for every case in run_cases.py's JSON lines, runs the engine with the render's light
(--lighting uniform or top) and its radius, and compares the report's predicted errors with
the rendered E at the same band (1 mm): the plain print's, and that of the colours made for the
render's light (the "matched" variant, whose job is exactly this run; the default's colours are
made for a mixed light, which no single render shows). Prints each pair and their correlation.

  tests/fidelity/validate_model.py /tmp/countershade-fidelity/results.jsonl [--rays 128]
"""

import argparse
import json
import os
import subprocess
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("results")
    p.add_argument("--rays", type=int, default=128)
    p.add_argument("--band", type=float, default=1.0)
    p.add_argument("--engine", default=os.path.join(ROOT, "build", "cli", "countershade"))
    p.add_argument("--meshes", default="/tmp/countershade-fidelity/meshes")
    p.add_argument("--shared", default=os.path.join(os.path.dirname(ROOT), "shared"))
    args = p.parse_args()
    rows = {}
    for line in open(args.results):
        r = json.loads(line)
        if r["band_mm"] == args.band and "matched" in r["variants"]:
            rows[(r["mesh"], r["size_mm"], r["radius_mm"], r["light"])] = r
    pairs = []  # (kind, rendered, predicted, case)
    with tempfile.TemporaryDirectory() as tmp:
        for (mesh, size, radius, light), r in sorted(rows.items()):
            path = (os.path.join(args.shared, "meshes", "stanford-bunny.obj") if mesh == "bunny"
                    else os.path.join(args.meshes, mesh + ".ply"))
            report = os.path.join(tmp, "report.json")
            subprocess.run([args.engine, "enhance", path, "-o", os.path.join(tmp, "out.ply"),
                            "--height-mm", f"{size:g}", "--orient", "y-up" if mesh == "bunny" else "keep",
                            "--radius-mm", f"{r['engine_radius_mm']:.4g}", "--lighting", light,
                            "--rays", str(args.rays), "--report", report, "--quiet"], check=True)
            score = json.load(open(report))["detail_score"]
            case = f"{mesh} {size:g} mm R {radius:g} {light}"
            matched = r["variants"]["matched"]["e"]
            pairs.append(("plain", r["plain_e"], score["plain_error"], case))
            pairs.append(("matched", matched, score["enhanced_error"], case))
            print(f"{case}: plain rendered {r['plain_e']:.3f} predicted {score['plain_error']:.3f}; "
                  f"matched rendered {matched:.3f} predicted {score['enhanced_error']:.3f}", flush=True)
    rendered = np.array([x[1] for x in pairs])
    predicted = np.array([x[2] for x in pairs])
    print(f"\n{len(pairs)} pairs at the {args.band:g} mm band: correlation "
          f"{np.corrcoef(rendered, predicted)[0, 1]:.3f}")
    for kind in ("plain", "matched"):
        sel = [i for i, x in enumerate(pairs) if x[0] == kind]
        if len(sel) > 2:
            print(f"  {kind} alone ({len(sel)}): {np.corrcoef(rendered[sel], predicted[sel])[0, 1]:.3f}")


if __name__ == "__main__":
    main()
