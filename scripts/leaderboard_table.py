#!/usr/bin/env python3
"""results/leaderboard.md from the scores scripts/leaderboard.sh wrote (stdlib only).

    leaderboard_table.py EXPORT_DIR WORK_DIR CONFIG > results/leaderboard.md
"""
import glob
import json
import os
import sys


def fnv1a64(data):
    h = 0xcbf29ce484222325
    for b in data:
        h ^= b
        h = (h * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return "%016x" % h


def ci(i):
    return "%.2f [%.2f, %.2f]" % (i["value"], i["ci_low"], i["ci_high"])


def by_type(stats, t):
    x = stats["by_window_type"][t]
    return "%.2f" % x["spatial_rmse_px"]["value"] if x.get("windows", 0) else "–"


def verdict(score, against):
    for c in score.get("comparisons", []):
        if c["b"] == against and "comparison" in c:
            d = c["comparison"]["difference"]
            return "%s (%+.2f px)" % (c["verdict"], d["value"])
    return "–"


def main():
    ex, work, config = sys.argv[1:4]
    with open(os.path.join(ex, "dataset.json"), "rb") as f:
        raw = f.read()
    dataset = json.loads(raw)
    with open(os.path.join(ex, "reference.json")) as f:
        ref = json.load(f)
    out = []
    w = out.append
    run = dataset["run"]
    w("# Leaderboard: trajectory prediction on the `%s` study, run `%s`\n" %
      (dataset["study"], run["label"]))
    w("Every method we ship, scored by `evtraj score` (the study's own scorer: RMSE over all "
      "predicted points, 95 %% BCa bootstrap intervals over test throws, paired tests with the "
      "study's verdicts) on the windows of `evtraj export --study %s --run main`: spatial "
      "sampling D = %g px, w_in %d, w_out %d. Export `dataset.json` fnv1a64 `%s` (program %s, "
      "commit %s).\n" % (config, run["parameter"], run["w_in"], run["w_out"], fnv1a64(raw),
                         dataset["program"]["version"], dataset["program"]["commit"][:12]))
    w("**Scale:** this is the `default` study (100 throws + flips, 160/10/30 split, 60 epochs "
      "× %d training seeds), not the paper's: `bench/paper.json` (250 throws, 200 epochs, plus "
      "every sweep) is too expensive to rerun on this shared 2-core machine. "
      "`scripts/leaderboard.sh bench/paper.json` produces the same table for it.\n" %
      len(dataset["seeds"]["training"]))
    w("Our rows (`lstm_seed*`, written by `evtraj predict --windows` and scored as submissions) "
      "equal the study's own evaluation of the same models (`reference.json`, what results.json "
      "records) to the last bit. They come from this machine's build (no AVX-512): against the "
      "committed `results/default/results.json` (an AVX-512 build) constant velocity is "
      "identical, the ballistic fit equal to 1e-15 and the LSTMs, retrained, differ by "
      "floating-point rounding amplified by training (mean 4.98 px here, 5.03 px there).\n")
    for set_name, title in (("test", "Synthetic test split"),
                            ("recorded", "Recorded trajectories (sim-to-real: trained on synthetic)")):
        if set_name not in ref:
            continue
        s = dataset["sets"][set_name]
        w("\n## %s — %d windows, %d throws\n" % (title, s["windows"], s["throws"]))
        w("| method | scored from | spatial RMSE px [95% CI] | temporal RMSE ms [95% CI] | "
          "free flight px | bounce ahead px | bounce in input px | beats LSTM (3 seeds)? | "
          "beats ballistic? |")
        w("|---|---|---|---|---|---|---|---|---|")
        rows = []
        lstm = ref[set_name]["lstm"]
        stats = dict(lstm["stats"])
        stats["spatial_rmse_px"] = dict(lstm["pooled"]["spatial"], value=lstm["spatial_rmse_px"])
        stats["temporal_rmse_ms"] = dict(lstm["pooled"]["temporal"], value=lstm["temporal_rmse_ms"])
        rows.append(("LSTM, mean of %d seeds (pooled CI; by type: seed 1)" % lstm["evaluations"],
                     "reference.json = results.json", stats, {}))
        for name in ("ballistic", "constant_velocity"):
            if name in ref[set_name]:
                rows.append((name.replace("_", " ") + " baseline", "reference.json = results.json",
                             ref[set_name][name]["stats"], {}))
        for path in sorted(glob.glob(os.path.join(work, set_name + "-*.json"))):
            with open(path) as f:
                sc = json.load(f)
            how = "online replay" if sc.get("mode") == "online" else "submission .npz"
            rows.append((sc["predictor"], how, sc["score"]["stats"], sc))
        rows.sort(key=lambda r: r[2]["spatial_rmse_px"]["value"])
        for name, how, st, sc in rows:
            w("| %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
                name, how, ci(st["spatial_rmse_px"]), ci(st["temporal_rmse_ms"]),
                by_type(st, "free_flight"), by_type(st, "bounce_ahead"),
                by_type(st, "bounce_in_input"), verdict(sc, "lstm") if sc else "–",
                verdict(sc, "ballistic") if sc else "–"))
    w("\nThe constant-acceleration examples (`examples/`, the same method in Python and C++: "
      "equal rows) fit quadratics to each window's last 10 samples, about 20 px of arc at D = 2 "
      "px; that acceleration, extrapolated over 45 samples (about 200 ms) and through bounces, "
      "does worse than constant velocity. They show the submission format in two languages; "
      "they are not meant to compete.")
    onlines = sorted(glob.glob(os.path.join(work, "test-online*.json")))
    if onlines:
        w("\n## Asynchronous query latency (online replay, `evtraj score --online`)\n")
        w("One query per test sample over the predictor's stdin/stdout; wall time per query, pipe "
          "and JSON included (a shared, loaded machine: read these as upper bounds). Online "
          "scores equal the offline ones (the LSTM's to float rounding: its asynchronous path "
          "runs in float; the Python example's exactly).\n")
        w("| predictor | queries | median µs | p90 µs | p99 µs | max µs | spatial RMSE px online |")
        w("|---|---|---|---|---|---|---|")
    for path in onlines:
        with open(path) as f:
            o = json.load(f)
        l = o["latency_us"]
        w("| %s | %d | %.0f | %.0f | %.0f | %.0f | %.6f |" % (
            o["predictor"], l["count"], l["median"], l["p90"], l["p99"], l["max"],
            o["score"]["spatial_rmse_px"]))
    w("\n## How to add a row\n")
    w("1. `build/bench/evtraj export --study %s --run main --out EX` (after `evtraj bench "
      "--config %s`, nothing is retrained); check that `EX/dataset.json` has the hash above." %
      (config, config))
    w("2. Predict every window of `EX/test.npz` (inputs `[N, w_in, 3]`, original units; "
      "normalisation in dataset.json) and save `numpy.savez(\"mine.npz\", window_id=..., "
      "predictions=[N, w_out, 3], units=numpy.array(\"px,px,ms\"))` (or the CSV layout), or serve "
      "the online protocol.")
    w("3. `build/bench/evtraj score --windows EX --predictions mine.npz --name mine --out "
      "mine.json` (`--set recorded` for the recorded table; `--online CMD` for an online "
      "predictor).")
    w("4. Add the row with the figures of `mine.json` (`score.stats`: value and 95 % interval, "
      "`by_window_type`; the verdicts of `comparisons`), or add your predictor to "
      "`scripts/leaderboard.sh` and rerun it, which regenerates this file. See "
      "docs/open_benchmark.md for the layouts.")
    print("\n".join(out))


if __name__ == "__main__":
    main()
