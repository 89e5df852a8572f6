#!/usr/bin/env python3
"""The README's two limits tables of the blind TMD decision, re-measured.

Each cell draws `--records` records (default 12, seed 11) of the development set's
structures (`datasets/tmd-detection.toml`) with one TMD setting, 2-3 stations, no close mode
and no as-built TMD, decides them blind with `spanlab detection-set` and counts the TMDs
found (the report's rule: probability > 1/2, undecided records not found).

- by mass and damping: ambient records, TMDs tuned to f_opt, mu x xi_t/xi_opt;
- by mass and tuning: xi_t at the optimum, mu x f_t/f_opt, ambient records / hammer tests.

Usage: scripts/limits.py [--spanlab target/release/spanlab] [--seed 11] [--records 12]
Prints both tables as Markdown (about 3 minutes here).
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

MASS_RATIOS = ["0.005", "0.01", "0.02", "0.05", "0.10"]
DAMPINGS = [0.2, 0.5, 1.0, 1.5]
TUNINGS = [0.85, 0.90, 0.95, 1.00, 1.05, 1.10, 1.15]


def spec_text(base, edits):
    """The base spec with `key = value` lines replaced (every key must exist)."""
    lines = base.splitlines()
    for key, value in edits.items():
        hits = [i for i, l in enumerate(lines) if l.split("=")[0].strip() == key]
        if len(hits) != 1:
            sys.exit(f"datasets/tmd-detection.toml: no single `{key}` line to set")
        lines[hits[0]] = f"{key} = {value}"
    return "\n".join(lines) + "\n"


def found(spanlab, base, records, seed, edits):
    with tempfile.TemporaryDirectory(prefix="spanlab-limits-") as tmp:
        spec = os.path.join(tmp, "spec.toml")
        out = os.path.join(tmp, "out.json")
        with open(spec, "w") as f:
            f.write(spec_text(base, {"records": records, **edits}))
        subprocess.run(
            [spanlab, "detection-set", spec, "--seed", str(seed), "--out", out],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        with open(out) as f:
            doc = json.load(f)
    a, b = doc["summary"]["report"]["calibration"]
    return sum(
        1
        for o in doc["outcomes"]
        if not o["undecided"] and 1.0 / (1.0 + math.exp(-(a * o["llr"] + b))) > 0.5
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spanlab", default="target/release/spanlab")
    ap.add_argument("--spec", default="datasets/tmd-detection.toml")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--records", type=int, default=12)
    a = ap.parse_args()
    with open(a.spec) as f:
        base = f.read()
    common = {
        "tmd_fraction": 1.0,
        "stations": "[2, 3]",
        "as_built_fraction": 0.0,
        "close_mode_fraction": 0.0,
    }
    ambient, hammer = "[1.0, 0.0, 0.0]", "[0.0, 1.0, 0.0]"
    cell = lambda **e: found(a.spanlab, base, a.records, a.seed, {**common, **e})

    print(f"Detected out of {a.records} (seed {a.seed}), ambient records, tuned to f_opt:\n")
    print("| μ \\ ξ_t/ξ_opt | " + " | ".join(f"{d}" for d in DAMPINGS) + " |")
    print("|---" * (len(DAMPINGS) + 1) + "|")
    for mu in MASS_RATIOS:
        row = [
            cell(
                mass_ratio=f"[{mu}, {mu}]",
                damping_over_optimal=f"[{d}, {d}]",
                tuning="[1.0, 1.0]",
                excitation_weights=ambient,
            )
            for d in DAMPINGS
        ]
        print(f"| {mu} | " + " | ".join(str(n) for n in row) + " |", flush=True)

    print(f"\nDetected out of {a.records}, damped at the optimum, ambient / hammer:\n")
    print("| μ \\ q | " + " | ".join(f"{q:.2f}" for q in TUNINGS) + " |")
    print("|---" * (len(TUNINGS) + 1) + "|")
    for mu in MASS_RATIOS:
        row = []
        for q in TUNINGS:
            e = dict(
                mass_ratio=f"[{mu}, {mu}]",
                damping_over_optimal="[1.0, 1.0]",
                tuning=f"[{q}, {q}]",
            )
            row.append(
                f"{cell(**e, excitation_weights=ambient)} / {cell(**e, excitation_weights=hammer)}"
            )
        print(f"| {mu} | " + " | ".join(row) + " |", flush=True)


if __name__ == "__main__":
    main()
