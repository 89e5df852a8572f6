"""Train a TMD classifier on one field sweep and evaluate it on an independent one.

The two tables of `spanlab sweep --spec pipelines/field-sweep.toml` are read with polars:
the record-level rows (record_features/shard=*/part-0.parquet) and, joined to them, the
largest and smallest value over the record's stations of every channel-level feature
(features/shard=*/part-0.parquet). A gradient-boosting classifier (scikit-learn) is trained
on every numeric column except the labels and evaluated on a draw with another seed.
Prints the confusion matrix and the accuracy per family; `--json FILE` also writes them.

    python examples/classifier.py --train out/train --test out/test
    python examples/classifier.py --spanlab target/release/spanlab --n-train 6000 --n-test 1000

With `--spanlab`, the two draws are made first (seeds --seed-train and --seed-test).
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np
import polars as pl
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.metrics import confusion_matrix

# The truth of each record (README, record-level table): never a feature.
LABELS = [
    "tmd_present",
    "family",
    "excitation",
    "close_modes",
    "structure_frequency_hz",
    "tmd_frequency_hz",
    "tmd_mass_ratio",
    "tmd_tuning_ratio",
    "tmd_damping_over_optimal",
    "tmd_damping_ratio",
]
# Identity and partition columns.
IDENTITY = ["record", "level", "shard"]
# The channel table's labels (the moving load's and the TMD's truth) and identity.
CHANNEL_NOT_FEATURES = [
    "record",
    "channel",
    "level",
    "station_m",
    "window_start_s",
    "tmd_present",
    "mass_kg",
    "speed_m_per_s",
    "tmd_mass_kg",
    "tmd_frequency_hz",
    "tmd_damping_ratio",
    "roughness_rms_m",
    "fs_hz",
    "shard",
]


def read(folder):
    """The record-level rows with the stations' channel features, largest and smallest."""
    glob = lambda table: os.path.join(folder, table, "**", "*.parquet")
    records = pl.read_parquet(glob("record_features"), hive_partitioning=True)
    channels = pl.read_parquet(glob("features"), hive_partitioning=True)
    numeric = [
        c
        for c, t in channels.schema.items()
        if c not in CHANNEL_NOT_FEATURES and (t.is_numeric() or t == pl.Boolean)
    ]
    per_record = channels.group_by("record").agg(
        [pl.col(c).cast(pl.Float64).max().alias(f"stations_max_{c}") for c in numeric]
        + [pl.col(c).cast(pl.Float64).min().alias(f"stations_min_{c}") for c in numeric]
    )
    return records.join(per_record, on="record", how="left")


def feature_columns(table):
    """The numeric and flag columns that are not labels, identity or all null (a blind
    draw's `f0_prior_hz`, say)."""
    return [
        c
        for c, t in table.schema.items()
        if c not in LABELS + IDENTITY
        and (t.is_numeric() or t == pl.Boolean)
        and table[c].null_count() < table.height
    ]


def features(table, cols):
    """The feature matrix, NaN where a cell is null."""
    return table.select([pl.col(c).cast(pl.Float64) for c in cols]).to_numpy()


def sweep(spanlab, spec, out, n, seed):
    subprocess.run(
        [spanlab, "sweep", "--spec", spec, "--out", out, "--n", str(n), "--seed", str(seed), "-q"],
        check=True,
    )


def accuracy_rows(test, right):
    """Accuracy per family: the whole draw, 2-3 stations, and each family with 2-3 stations."""
    t = test.with_columns(pl.Series("right", right))
    multi = pl.col("stations") >= 2
    groups = [
        ("all", pl.lit(True)),
        ("2 or 3 stations", multi),
    ]
    for e in ["ambient", "hammer", "crossing"]:
        groups.append((f"{e}, 2-3 stations", multi & (pl.col("excitation") == e)))
    for f in ["light", "optimal", "detuned", "as-built", "bare"]:
        groups.append((f"TMD {f}, 2-3 stations", multi & (pl.col("family") == f)))
    groups.append(
        (
            "bare with close modes, 2-3 stations",
            multi & (pl.col("family") == "bare") & pl.col("close_modes"),
        )
    )
    for n in [1, 2, 3]:
        groups.append((f"{n} station{'s' if n > 1 else ''}", pl.col("stations") == n))
    rows = []
    for name, sel in groups:
        part = t.filter(sel)
        rows.append(
            {
                "group": name,
                "records": part.height,
                "correct": int(part["right"].sum()) if part.height else 0,
            }
        )
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train", help="a sweep's output folder to train on")
    ap.add_argument("--test", help="a sweep's output folder to evaluate on")
    ap.add_argument("--spanlab", help="the spanlab binary: make both draws first")
    ap.add_argument("--spec", default="pipelines/field-sweep.toml")
    ap.add_argument("--n-train", type=int, default=6000)
    ap.add_argument("--n-test", type=int, default=1000)
    ap.add_argument("--seed-train", type=int, default=101)
    ap.add_argument("--seed-test", type=int, default=202)
    ap.add_argument("--json", help="write the results here")
    a = ap.parse_args()

    if not a.spanlab:
        if not (a.train and a.test):
            ap.error("give --train and --test folders, or --spanlab to make them")
        evaluate(a)
        return
    tmp = tempfile.mkdtemp(prefix="spanlab-classifier-")
    try:
        a.train, a.test = os.path.join(tmp, "train"), os.path.join(tmp, "test")
        sweep(a.spanlab, a.spec, a.train, a.n_train, a.seed_train)
        sweep(a.spanlab, a.spec, a.test, a.n_test, a.seed_test)
        evaluate(a)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def evaluate(a):
    """Train on `a.train`, evaluate on `a.test`, print (and write `a.json`)."""
    train, test = read(a.train), read(a.test)
    cols = feature_columns(train)
    missing = [c for c in cols if c not in test.columns]
    if missing:
        sys.exit(f"the test table lacks the training features {missing}")
    x_train, x_test = features(train, cols), features(test, cols)
    y_train = train["tmd_present"].to_numpy().astype(int)
    y_test = test["tmd_present"].to_numpy().astype(int)

    model = HistGradientBoostingClassifier(max_iter=400, learning_rate=0.05, random_state=0)
    model.fit(x_train, y_train)
    pred = model.predict(x_test)
    right = pred == y_test
    multi = test["stations"].to_numpy() >= 2

    cm = confusion_matrix(y_test, pred, labels=[0, 1])
    cm_multi = confusion_matrix(y_test[multi], pred[multi], labels=[0, 1])
    rows = accuracy_rows(test, right)
    print(f"trained on {train.height} records ({len(cols)} features), tested on {test.height}")
    for name, m in [("all records", cm), ("2 or 3 stations", cm_multi)]:
        print(f"confusion matrix, {name} (rows: truth no TMD / TMD; columns: predicted)")
        print(f"  {m[0, 0]:6d} {m[0, 1]:6d}\n  {m[1, 0]:6d} {m[1, 1]:6d}")
    print(f"{'group':<38} {'records':>8} {'accuracy':>9}")
    for r in rows:
        acc = r["correct"] / r["records"] if r["records"] else float("nan")
        print(f"{r['group']:<38} {r['records']:>8} {100 * acc:>8.1f}%")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(
                {
                    "train_records": train.height,
                    "test_records": test.height,
                    "features": cols,
                    "confusion": cm.tolist(),
                    "confusion_2_3_stations": cm_multi.tolist(),
                    "accuracy": rows,
                },
                f,
                indent=2,
            )


if __name__ == "__main__":
    main()
