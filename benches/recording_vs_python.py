"""Recording benchmark: spanlab's .rrd of the paper run against the Python SDK writing a
comparable recording, in the same script on the same machine.

spanlab logs whole arrays with send_columns. The Python peer does what a straightforward
script does: one `rr.log` call per animation frame for the beam shape (97 points, every 4th
sample of 128 Hz, as spanlab), the moving mass and the TMD, plus `send_columns` for the three
acceleration channels and one image per spectrogram. Its shape values are a stand-in
(a_L1(t) times the first mode shape): the sizes and calls match, not the physics.

Usage: python benches/recording_vs_python.py [path/to/spanlab]   (needs rerun-sdk==0.36.3)
Prints the median times over 5 runs and the ratio.
"""

import csv
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
import rerun as rr

SPANLAB = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
    os.environ.get("CARGO_TARGET_DIR", "target"), "release", "spanlab")
RUNS = 5
L = 5.83


def spanlab_run(tmp, k):
    csv_path = os.path.join(tmp, f"paper-{k}.csv")
    rrd_path = os.path.join(tmp, f"paper-{k}.rrd")
    t0 = time.perf_counter()
    out = subprocess.run([SPANLAB, "simulate", "-q", "--json", "--out", csv_path, "--rrd", rrd_path],
                         check=True, capture_output=True, text=True).stdout
    wall = time.perf_counter() - t0
    rec = json.loads(out)["recording"]
    return rec["seconds"], wall, rec["rrd_bytes"], csv_path


def python_run(tmp, k, t, acc):
    path = os.path.join(tmp, f"python-{k}.rrd")
    t0 = time.perf_counter()
    rec = rr.RecordingStream("spanlab-bench")
    rec.save(path)
    xs = np.linspace(0.0, L, 97)
    shape = np.sin(math.pi * xs / L)
    frames = range(0, len(t), 4)
    scale = 500.0
    for i in frames:
        rec.set_time("time", duration=float(t[i]))
        z = -scale * acc["L1"][i] * 1e-2 * shape
        rec.log("structure/beam/deflected", rr.LineStrips3D([np.column_stack([xs, np.zeros_like(xs), z])]))
        x_m = min(0.33 * t[i], 1.1 * L)
        rec.log("structure/moving_mass", rr.Boxes3D(centers=[[x_m, 0.0, 0.15]], half_sizes=[[0.15, 0.15, 0.15]]))
        rec.log("structure/tmds/tmd1/mass", rr.Boxes3D(centers=[[2.7, 0.0, -0.6 + z[44]]], half_sizes=[[0.12, 0.12, 0.12]]))
        rec.log("structure/tmds/tmd1/spring", rr.LineStrips3D([[[2.7, 0.0, z[44]], [2.7, 0.0, -0.6 + z[44]]]]))
    for name, a in acc.items():
        rec.send_columns(f"sensors/{name}", indexes=[rr.TimeColumn("time", duration=t)],
                         columns=rr.Scalars.columns(scalars=a))
        img = np.zeros((153, 268, 3), dtype=np.uint8)
        rec.log(f"spectra/{name}/spectrogram", rr.Image(img), static=True)
    rec.flush()
    rec.disconnect()
    return time.perf_counter() - t0, os.path.getsize(path)


def main():
    with tempfile.TemporaryDirectory() as tmp:
        sp = [spanlab_run(tmp, k) for k in range(RUNS)]
        with open(sp[0][3]) as f:
            rows = list(csv.DictReader(f))
        t = np.array([float(r["time_s"]) for r in rows])
        acc = {n: np.array([float(r[f"acc_{n}_m_per_s2"]) for r in rows]) for n in ("L1", "Q3", "tmd1")}
        py = [python_run(tmp, k, t, acc) for k in range(RUNS)]
    rec_s = statistics.median(s[0] for s in sp)
    wall_s = statistics.median(s[1] for s in sp)
    py_s = statistics.median(p[0] for p in py)
    print(f"spanlab: recording written in {1e3 * rec_s:.1f} ms ({sp[0][2] / 1e6:.2f} MB); "
          f"whole `spanlab simulate --rrd` process {1e3 * wall_s:.1f} ms")
    print(f"python SDK, per-frame calls: {1e3 * py_s:.1f} ms ({py[0][1] / 1e6:.2f} MB)")
    print(f"ratio python / spanlab recording: {py_s / rec_s:.1f}x; against the whole process: {py_s / wall_s:.1f}x")


if __name__ == "__main__":
    main()
