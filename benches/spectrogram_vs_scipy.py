"""Spectrogram of a one-hour 128 Hz record (460,800 samples) with the paper's window (Hann,
128 samples, 120 overlap): spanlab-signal against scipy.signal.spectrogram on the same
samples, best of 5 each, in one script. Prints both times and the ratio.

Run from the repository root: python benches/spectrogram_vs_scipy.py
(needs numpy and scipy; builds and runs spanlab-signal's `spectrogram_bench` example).
"""
import os
import subprocess
import tempfile
import time

import numpy as np
from scipy import signal

FS = 128.0
N = 3600 * 128


def main():
    rng = np.random.default_rng(1)
    t = np.arange(N) / FS
    x = 0.01 * np.sin(2 * np.pi * 7.1 * t) + 0.004 * np.sin(2 * np.pi * 14.4 * t) + 0.002 * rng.standard_normal(N)
    best_scipy = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        _, _, s = signal.spectrogram(x, fs=FS, window="hann", nperseg=128, noverlap=120,
                                     detrend="constant", scaling="density", mode="psd")
        best_scipy = min(best_scipy, time.perf_counter() - t0)
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "x.f64")
        x.astype("<f8").tofile(path)
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "spanlab-signal", "--example", "spectrogram_bench"], check=True)
        target = os.environ.get("CARGO_TARGET_DIR", "target")
        out = subprocess.run([os.path.join(target, "release", "examples", "spectrogram_bench"), path, "5"],
                             check=True, capture_output=True, text=True).stdout.split()
    ours, checksum = float(out[0]), float(out[1])
    agree = abs(checksum - float(s.sum())) / float(s.sum())
    print(f"samples {N}, frames {s.shape[1]}")
    print(f"scipy.signal.spectrogram: {best_scipy * 1e3:.1f} ms")
    print(f"spanlab-signal Stft:      {ours * 1e3:.1f} ms")
    print(f"ratio scipy / spanlab: {best_scipy / ours:.1f}x (checksums agree to {agree:.1e})")


if __name__ == "__main__":
    main()
