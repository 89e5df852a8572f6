#!/usr/bin/env python3
"""What an ideal lone-mode spectrum test could find on a detection-set draw.

Reads the outcomes JSON of `spanlab detection-set ... --out FILE.json` and, for its ambient
records with 2-3 stations, the `spectrum_bound` of each: the `merged-pair` fit's
log-likelihood gain G on the record's expected spectrum (nats). Under a bare span twice the
gain of the fitted pair's three further parameters is chi-squared with 3 degrees of freedom;
under a TMD it is noncentral chi-squared with noncentrality 2G (Wilks; the expected
log-likelihood is the log-likelihood of the expected spectrum, since Whittle's is linear in
the data). So a test of the lone mode's spectrum at 1 % false alarms finds a TMD with
probability P(ncx2(3, 2G) > chi2.isf(0.01, 3)), and the mean of that over a family is the
share that any such test could find there, at a perfectly identified mode.

Also prints, for the bare spans, the record's own statistic less the expected one at the
same peak: chi2(3)/2 in theory (median 1.18, quartiles 0.61 and 2.05).

Usage: spectrum_bound.py OUTCOMES.json   (needs scipy)
"""

import json
import math
import sys

from scipy.stats import chi2, ncx2

FALSE_ALARMS = 0.01


def main(path):
    with open(path) as f:
        doc = json.load(f)
    a, b = doc["summary"]["report"]["calibration"]
    threshold = chi2.isf(FALSE_ALARMS, 3)
    families = {}
    bare_excess = []
    for o in doc["outcomes"]:
        bound = o.get("spectrum_bound")
        if bound is None or o["family"]["stations"] < 2:
            continue
        p = 0.5 if o["undecided"] else 1.0 / (1.0 + math.exp(-(a * o["llr"] + b)))
        right = (p > 0.5) == o["label"]
        gain = max(bound["gain"] or 0.0, 0.0)
        power = ncx2.sf(threshold, 3, 2.0 * gain) if gain > 0 else FALSE_ALARMS
        row = families.setdefault(o["family"]["tmd"], [0, 0.0, 0])
        row[0] += 1
        row[1] += power
        row[2] += right
        if not o["label"] and bound["statistic"] is not None and bound["record_statistic"] is not None:
            bare_excess.append(bound["record_statistic"] - bound["statistic"])
    print(f"ambient records, 2-3 stations ({path}, calibration a = {a:.3f}, b = {b:.3f})")
    print(f"{'family':<10} {'records':>8} {'ideal test':>11} {'decided right':>14}")
    for fam in ["light", "optimal", "detuned", "as-built", "bare"]:
        if fam not in families:
            continue
        n, power, right = families[fam]
        ideal = f"{100 * power / n:.1f} %" if fam != "bare" else "-"
        print(f"{fam:<10} {n:>8} {ideal:>11} {100 * right / n:>12.1f} %")
    if bare_excess:
        bare_excess.sort()
        q = lambda f: bare_excess[int(f * (len(bare_excess) - 1))]
        print(
            f"bare spans ({len(bare_excess)}): record's statistic less the expected, "
            f"quartiles {q(0.25):.2f}, {q(0.5):.2f}, {q(0.75):.2f} "
            f"(chi2(3)/2: {chi2.ppf(0.25, 3) / 2:.2f}, {chi2.ppf(0.5, 3) / 2:.2f}, "
            f"{chi2.ppf(0.75, 3) / 2:.2f})"
        )


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
