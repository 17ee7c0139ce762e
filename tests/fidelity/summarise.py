#!/usr/bin/python3
"""The fidelity benchmark's verdict: reads run_cases.py's JSON lines and prints the README table
with issue 11's criteria checked per case and band:
  gain:     the default's E <= 0.7 x the plain print's E wherever the plain E > 2 x noise E
  no harm:  the default's E <= the plain E + noise E everywhere
  contrast: the default's amplitude ratio within 0.8 .. 1.25

  tests/fidelity/summarise.py /tmp/countershade-fidelity/results.jsonl [--variant default]
"""

import argparse
import json
import os

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def readable(command, work):
    """The command as a reader would type it from the repository root."""
    shared = os.path.join(os.path.dirname(ROOT), "shared")
    return command.replace(ROOT + "/", "").replace(work, "$WORK").replace(shared, "../shared")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("results")
    p.add_argument("--variant", default="default")
    p.add_argument("--work", default="/tmp/countershade-fidelity")
    args = p.parse_args()
    rows = {}
    for line in open(args.results):
        r = json.loads(line)
        if args.variant in r["variants"]:
            key = (r["mesh"], r["size_mm"], r["radius_mm"], r["light"], r["band_mm"])
            rows[key] = r  # the last run of a case wins
    counts = {"gain": [0, 0], "no harm": [0, 0], "contrast": [0, 0]}
    print("| mesh | size mm | R mm | light | band mm | noise E | E plain | E default | "
          "default / plain | amplitude plain -> default | verdict |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for key in sorted(rows):
        r = rows[key]
        v = r["variants"][args.variant]
        plain, enhanced, noise = r["plain_e"], v["e"], r["noise_e"]
        failed = []
        if plain > 2 * noise:
            counts["gain"][1] += 1
            if enhanced <= 0.7 * plain:
                counts["gain"][0] += 1
            else:
                failed.append("gain")
        counts["no harm"][1] += 1
        if enhanced <= plain + noise:
            counts["no harm"][0] += 1
        else:
            failed.append("harm")
        counts["contrast"][1] += 1
        if 0.8 <= v["amplitude"] <= 1.25:
            counts["contrast"][0] += 1
        else:
            failed.append("contrast")
        verdict = "ok" if not failed else "FAIL " + ", ".join(failed)
        print(f"| {key[0]} | {key[1]:g} | {key[2]:g} | {key[3]} | {key[4]:g} | {noise:.3f} | "
              f"{plain:.3f} | {enhanced:.3f} | {enhanced / plain:.2f} | "
              f"{r['plain_amplitude']:.2f} -> {v['amplitude']:.2f} | {verdict} |")
    print()
    for name, (ok, total) in counts.items():
        print(f"{name}: {ok} of {total} pass")
    commands = sorted({(r["mesh"], r["size_mm"], r["radius_mm"], r["variants"][args.variant]["command"])
                       for r in rows.values()})
    print("\nEngine commands:")
    for mesh, size, radius, command in commands:
        print(f"- {mesh}, {size:g} mm, R {radius:g} mm: `{readable(command, args.work)}`")


if __name__ == "__main__":
    main()
