#!/usr/bin/env python3
"""A constant-acceleration predictor for the evtraj open benchmark, with NumPy only.

Reads one window set of an export (`evtraj export --format npz`), predicts every window and
writes a submission for `evtraj score`:

    python3 predict.py EXPORT_DIR predictions.npz [--set test]
    evtraj score --windows EXPORT_DIR --predictions predictions.npz --name const_accel_py

Per window: x(t) and y(t) are fitted as quadratics (least squares) to the last FIT inputs, with
times rebuilt from the inputs' dt (now = 0 at the last input). Future samples are placed as the
sampler would: where the fitted curve has travelled j * (mean input step) when the steps are
more regular than the intervals (spatial sampling), else at j * (mean input dt) (fixed rate).
examples/cpp_const_accel/const_accel.cc is the same method in C++; the test checks they agree.
"""
import argparse
import json
import os

import numpy as np

FIT = 10          # input points the quadratics are fitted to
SUBSTEPS = 16     # arc-length integration steps per mean input interval
SPAN = 4          # the arc-length grid covers SPAN * w_out mean intervals


def cv(values):
    mean = values.mean()
    return values.std() / mean if mean > 0 else np.inf


def predict_window(inp, w_out):
    w_in = inp.shape[0]
    dt = inp[:, 2]
    t = np.zeros(w_in)
    for k in range(w_in - 1, 0, -1):
        t[k - 1] = t[k] - dt[k]
    m = min(w_in, FIT)
    deg = min(2, m - 1)
    a = np.vander(t[-m:], deg + 1, increasing=True)           # 1, t, t^2
    cx = np.linalg.lstsq(a, inp[-m:, 0], rcond=None)[0]
    cy = np.linalg.lstsq(a, inp[-m:, 1], rcond=None)[0]

    def at(times):
        v = np.vander(np.atleast_1d(times), deg + 1, increasing=True)
        return v @ cx, v @ cy

    mean_dt = dt.mean()
    steps = np.hypot(np.diff(inp[:, 0]), np.diff(inp[:, 1]))
    mean_step = steps.mean() if steps.size else 0.0
    j = np.arange(1, w_out + 1, dtype=float)
    toa = j * mean_dt
    if mean_step > 0 and mean_dt > 0 and cv(steps) < cv(dt):
        h = mean_dt / SUBSTEPS
        grid = h * np.arange(0, SUBSTEPS * SPAN * w_out + 1)
        gx, gy = at(grid)
        cum = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(gx), np.diff(gy)))])
        s = j * mean_step
        i = np.searchsorted(cum, s, side="left")
        ok = i < cum.size
        ii = i[ok]
        toa[ok] = grid[ii - 1] + h * (s[ok] - cum[ii - 1]) / (cum[ii] - cum[ii - 1])
    px, py = at(toa)
    return np.stack([px, py, toa], axis=1)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("export_dir")
    p.add_argument("out")
    p.add_argument("--set", default="test")
    args = p.parse_args()
    with open(os.path.join(args.export_dir, "dataset.json")) as f:
        dataset = json.load(f)
    entry = dataset["sets"][args.set]
    data = np.load(os.path.join(args.export_dir, entry["file"]))
    inputs = data["inputs"]
    w_out = data["targets"].shape[1]
    pred = np.stack([predict_window(x, w_out) for x in inputs]) if len(inputs) else \
        np.zeros((0, w_out, 3))
    np.savez(args.out, window_id=data["window_id"], predictions=pred, units=np.array("px,px,ms"))


if __name__ == "__main__":
    main()
