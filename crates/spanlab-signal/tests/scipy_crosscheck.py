"""Recompute spanlab-signal's spectra with scipy.signal on the same samples and compare.

Usage: python scipy_crosscheck.py CASES.json  (written by tests/scipy_crosscheck.rs).
Exits 1 if any case differs by more than its tolerance (max |a - b| / max |b|).
"""
import json
import sys

import numpy as np
from scipy import signal


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        return float("inf")
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def main(path):
    with open(path) as f:
        cases = json.load(f)
    worst = 0.0
    failed = []
    for c in cases:
        x = np.asarray(c["x"], float)
        fs = c["fs"]
        kind = c["kind"]
        if kind == "periodogram":
            f, p = signal.periodogram(x, fs=fs, window=c["window"], detrend=c["detrend"],
                                      nfft=c.get("nfft"), scaling="density")
            got = [(f, c["freqs"]), (p, c["values"])]
        elif kind == "welch":
            f, p = signal.welch(x, fs=fs, window=c["window"], nperseg=c["nperseg"],
                                noverlap=c["noverlap"], nfft=c.get("nfft"), detrend=c["detrend"],
                                average=c["average"], scaling="density")
            got = [(f, c["freqs"]), (p, c["values"])]
        elif kind == "spectrogram":
            f, t, s = signal.spectrogram(x, fs=fs, window=c["window"], nperseg=c["nperseg"],
                                         noverlap=c["noverlap"], nfft=c.get("nfft"),
                                         detrend=c["detrend"], scaling="density", mode="psd")
            ours = np.asarray(c["values"], float).reshape(len(c["times"]), len(c["freqs"])).T
            got = [(f, c["freqs"]), (t, c["times"]), (s, ours)]
        else:
            raise SystemExit(f"unknown case kind {kind}")
        err = max(rel(ours_, theirs) for theirs, ours_ in got)
        worst = max(worst, err)
        status = "ok" if err <= c["tol"] else "FAIL"
        print(f"{status} {c['name']}: max relative difference {err:.3e} (tolerance {c['tol']:g})")
        if err > c["tol"]:
            failed.append(c["name"])
    print(f"{len(cases) - len(failed)} passed, {len(failed)} failed; worst {worst:.3e}")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main(sys.argv[1])
