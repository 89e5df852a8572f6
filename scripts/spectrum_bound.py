#!/usr/bin/env python3
"""What an ideal lone-mode spectrum test could find on a detection-set draw.

Reads the outcomes JSON of `spanlab detection-set ... --out FILE.json` and, for its ambient
records and hammer tests with 2-3 stations (each excitation on its own), the
`spectrum_bound` of each: the `merged-pair` fit's log-likelihood gain G on the record's
expected spectrum (nats; a hammer test's: its free decay's whole-record DFT, whose lines
weigh as the test weighs them). Were the fitted lines
independent and the single mode nested in the pair, twice the fitted pair's gain would be
chi-squared with 3 degrees of freedom on a bare span and noncentral with noncentrality 2G on
a TMD (Wilks). Neither holds exactly: neighbouring Hann cells correlate, which inflates the
gain by a factor c, read here off the bare spans (the interquartile range of the record's
statistic less the expected one, over chi2(3)/2's), and the single mode is the pair's limit
of no TMD just outside its mass range (a hammer test's DFT has no Hann cells, and its
bare spans' spread is under chi2(3)/2's, so c is 1 there). So the ideal test's power is given for
noncentrality 2G/c, at 1 % false alarms and at the decision's own false-alarm rate on these
bare spans; its mean over a family is the share that a test of the lone mode's spectrum
could find there, at a perfectly identified mode.

Usage: spectrum_bound.py OUTCOMES.json   (needs scipy)
"""

import json
import math
import sys

from scipy.stats import chi2, ncx2

FALSE_ALARMS = 0.01


def probability(o, a, b):
    """The report's rule: 1/2 when undecided, else the calibrated logistic."""
    return 0.5 if o["undecided"] else 1.0 / (1.0 + math.exp(-(a * o["llr"] + b)))


def main(path):
    with open(path) as f:
        doc = json.load(f)
    for excitation in ["ambient", "hammer"]:
        report(doc, path, excitation)


def report(doc, path, excitation):
    a, b = doc["summary"]["report"]["calibration"]
    records = []
    for o in doc["outcomes"]:
        bound = o.get("spectrum_bound")
        if bound is None or o["family"]["stations"] < 2 or o["family"]["excitation"] != excitation:
            continue
        right = (probability(o, a, b) > 0.5) == o["label"]
        records.append((o, bound, right))
    bare = [(o, bd) for o, bd, _ in records if not o["label"]]
    excess = sorted(
        bd["record_statistic"] - bd["statistic"]
        for _, bd in bare
        if bd["statistic"] is not None and bd["record_statistic"] is not None
    )
    q = lambda f: excess[int(f * (len(excess) - 1))]
    theory = (chi2.ppf(0.75, 3) - chi2.ppf(0.25, 3)) / 2
    c = max((q(0.75) - q(0.25)) / theory, 1.0) if len(excess) >= 8 else 1.0
    false_alarms = sum(1 for o, _, right in records if not o["label"] and not right)
    fa_rate = max(false_alarms / max(len(bare), 1), 1e-3)

    def power(gain, fa, scale):
        threshold = chi2.isf(fa, 3)
        return ncx2.sf(threshold, 3, 2.0 * gain / scale) if gain > 0 else fa

    if not records:
        return
    print(f"{excitation} records, 2-3 stations ({path}, calibration a = {a:.3f}, b = {b:.3f})")
    quartiles = (
        f"quartiles {q(0.25):.2f}, {q(0.5):.2f}, {q(0.75):.2f}" if excess else "no quartiles"
    )
    print(
        f"bare spans ({len(excess)} fitted): record's statistic less the expected, {quartiles} "
        f"(chi2(3)/2: {chi2.ppf(0.25, 3) / 2:.2f}, "
        f"{chi2.ppf(0.5, 3) / 2:.2f}, {chi2.ppf(0.75, 3) / 2:.2f}): c = {c:.2f}; "
        f"the decision's false alarms {false_alarms} of {len(bare)} ({100 * fa_rate:.1f} %)"
    )
    print(
        f"{'family':<10} {'records':>8} {'1 %, c=1':>9} {'1 %, c':>8} "
        f"{'FA as decision, c':>18} {'decided right':>14}"
    )
    for fam in ["light", "optimal", "detuned", "as-built", "bare"]:
        rows = [(bd, right) for o, bd, right in records if o["family"]["tmd"] == fam]
        if not rows:
            continue
        gains = [max(bd["gain"] or 0.0, 0.0) for bd, _ in rows]
        share = lambda fa, scale: f"{100 * sum(power(g, fa, scale) for g in gains) / len(rows):.1f} %"
        cells = ("-", "-", "-") if fam == "bare" else (
            share(FALSE_ALARMS, 1.0), share(FALSE_ALARMS, c), share(fa_rate, c))
        right = 100 * sum(r for _, r in rows) / len(rows)
        print(f"{fam:<10} {len(rows):>8} {cells[0]:>9} {cells[1]:>8} {cells[2]:>18} {right:>12.1f} %")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
