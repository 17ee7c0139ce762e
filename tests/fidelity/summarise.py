#!/usr/bin/python3
"""The fidelity benchmark's verdict: reads run_cases.py's JSON lines and prints the README table
with issue 11's criteria checked per case, band and variant:
  gain:     the variant's E <= 0.7 x the plain print's E wherever the plain E > 2 x noise E
  no harm:  the variant's E <= the plain E + noise E everywhere
  contrast: the variant's amplitude ratio within 0.8 .. 1.25

  tests/fidelity/summarise.py /tmp/countershade-fidelity/results.jsonl [--variants default,matched]

It also prints the criteria per light, and the worst amplitude and E / plain E per light and
variant.
"""

import argparse
import json
import os

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def readable(command, work):
    """The command as a reader would type it from the repository root."""
    shared = os.path.join(os.path.dirname(ROOT), "shared")
    return command.replace(ROOT + "/", "").replace(work, "$WORK").replace(shared, "../shared")


def verdict(r, v, counts):
    """The three criteria for one variant in one row; updates counts, returns the failures."""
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
    return failed


def main():
    p = argparse.ArgumentParser()
    p.add_argument("results")
    p.add_argument("--variants", default="default,matched",
                   help="comma-separated; rows lacking one of them are left out")
    p.add_argument("--work", default="/tmp/countershade-fidelity")
    args = p.parse_args()
    variants = args.variants.split(",")
    rows = {}
    for line in open(args.results):
        r = json.loads(line)
        if all(v in r["variants"] for v in variants):
            key = (r["mesh"], r["size_mm"], r["radius_mm"], r["light"], r["band_mm"])
            rows[key] = r  # the last run of a case wins
    counts = {v: {"gain": [0, 0], "no harm": [0, 0], "contrast": [0, 0]} for v in variants}
    by_light = {}
    print("| mesh | size mm | R mm | light | band mm | noise E | E plain | " +
          " | ".join(f"E {v} (/ plain)" for v in variants) + " | amplitude plain | " +
          " | ".join(f"amplitude {v}" for v in variants) + " | verdict |")
    print("|" + "---|" * (9 + 2 * len(variants)))
    for key in sorted(rows):
        r = rows[key]
        verdicts = []
        for name in variants:
            failed = verdict(r, r["variants"][name], counts[name])
            light = by_light.setdefault((key[3], name), {
                "gain": [0, 0], "no harm": [0, 0], "contrast": [0, 0], "amps": [], "ratios": []})
            verdict(r, r["variants"][name], light)
            light["amps"].append(r["variants"][name]["amplitude"])
            light["ratios"].append(r["variants"][name]["e"] / r["plain_e"])
            if failed:
                verdicts.append(f"{name}: " + ", ".join(failed))
        es = " | ".join(f"{r['variants'][v]['e']:.3f} ({r['variants'][v]['e'] / r['plain_e']:.2f})"
                        for v in variants)
        amps = " | ".join(f"{r['variants'][v]['amplitude']:.2f}" for v in variants)
        print(f"| {key[0]} | {key[1]:g} | {key[2]:g} | {key[3]} | {key[4]:g} | {r['noise_e']:.3f} | "
              f"{r['plain_e']:.3f} | {es} | {r['plain_amplitude']:.2f} | {amps} | "
              f"{'ok' if not verdicts else '; '.join(verdicts)} |")
    print()
    for name in variants:
        print(f"{name}: " + ", ".join(f"{c} {ok} of {total} pass"
                                      for c, (ok, total) in counts[name].items()))
    print("\n| light | variant | gain | no harm | contrast | amplitude min / max | "
          "E / plain E median / max |")
    print("|---|---|---|---|---|---|---|")
    for (light, name), c in sorted(by_light.items()):
        ratios = sorted(c["ratios"])
        print(f"| {light} | {name} | " + " | ".join(f"{c[k][0]} / {c[k][1]}" for k in
                                                   ("gain", "no harm", "contrast")) +
              f" | {min(c['amps']):.2f} / {max(c['amps']):.2f} | "
              f"{ratios[len(ratios) // 2]:.2f} / {ratios[-1]:.2f} |")
    print("\nEngine commands ($WORK is the work folder; renders: run_cases.py):")
    for name in variants:
        commands = sorted({(r["mesh"], r["size_mm"], r["radius_mm"], r["light"] if "lighting" in
                            r["variants"][name]["command"] else "",
                            r["variants"][name]["command"]) for r in rows.values()})
        print(f"\n{name}:\n")
        for mesh, size, radius, light, command in commands:
            print(f"- {mesh}, {size:g} mm, R {radius:g} mm{', ' + light if light else ''}: "
                  f"`{readable(command, args.work)}`")


if __name__ == "__main__":
    main()
