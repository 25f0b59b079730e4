#!/usr/bin/env python3
"""predict.py's constant-acceleration predictor behind the online protocol of `evtraj score --online`.

    evtraj score --windows EXPORT_DIR --online "python3 examples/python_const_accel/online.py"

One JSON line in per sample, one out (docs/open_benchmark.md). Its window inputs are built from
the samples exactly as evtraj builds them (dt = (t_j - t_{j-1}) * 1e-3 ms), so its online score
equals predict.py's offline one to the last bit.
"""
import json
import sys

import numpy as np

from predict import predict_window


def main():
    w_in = w_out = 0
    history = []
    for line in sys.stdin:
        q = json.loads(line)
        if q["type"] == "hello":
            w_in, w_out = q["w_in"], q["w_out"]
            reply = {"ok": True}
        else:
            if q["first"]:
                history = []
            history.append((q["t_us"], q["x_px"], q["y_px"]))
            history = history[-(w_in + 1):]
            if len(history) < w_in + 1:
                reply = {"prediction": None}
            else:
                h = history
                inp = np.array([[h[k][1], h[k][2], (h[k][0] - h[k - 1][0]) * 1e-3]
                                for k in range(1, w_in + 1)])
                reply = {"prediction": predict_window(inp, w_out).tolist()}
        sys.stdout.write(json.dumps(reply) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
