#!/usr/bin/env python3
"""Runs a convergence series of a diffusion deck (paper Figs. 5, 6, 9) and writes OUT/series.csv for plot_diffusion.py.

Usage: /usr/bin/python3 tools/diffusion_series.py DECK --vary cells|dt --values V [V ...] --out DIR
           [--set key=value ...] [--group NAME] [--append] [--horizon build/default/horizon] [--metric max|final]
--vary cells sets discretization.cells to [V] * dimension; --vary dt sets time.dt = V. Each run goes to DIR/run-<V>
(fields off); series.csv gets group, vary, value, cells, dx, dt, steps, error (max_relative_error or
final_relative_error), wall_seconds, and the observed rate between consecutive rows of the group is printed.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("deck")
    ap.add_argument("--vary", choices=["cells", "dt"], required=True)
    ap.add_argument("--values", nargs="+", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--group", default="")
    ap.add_argument("--append", action="store_true")
    ap.add_argument("--metric", choices=["max", "final"], default="max")
    ap.add_argument("--horizon", default=os.environ.get("HORIZON", "build/default/horizon"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    path = os.path.join(a.out, "series.csv")
    fields = ["group", "vary", "value", "cells", "dx", "dt", "steps", "error", "metric", "wall_seconds"]
    rows = []
    if a.append and os.path.exists(path):
        rows = list(csv.DictReader(open(path)))
    prev = None
    for v in a.values:
        run_dir = os.path.join(a.out, f"run-{a.group + '-' if a.group else ''}{v}")
        over = list(a.set) + ["output.fields=false", "output.every=0"]
        if a.vary == "cells":
            dim = None
            over.append(f"discretization.cells=[{v}]")  # fixed below once the dimension is known
        else:
            over.append(f"time.dt={v}")
        # The dimension: from a check of the deck's resolved cells (cheap: read the deck text).
        if a.vary == "cells":
            import re
            text = open(a.deck).read()
            m = re.search(r"cells:\s*\[([^\]]*)\]", text)
            dim = len(m.group(1).split(",")) if m else 1
            over[-1] = "discretization.cells=[" + ", ".join([v] * dim) + "]"
        cmd = [a.horizon, "run", a.deck, "--out", run_dir, "--force", "-q"] + over
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            print(" ".join(cmd), "\n", r.stdout, r.stderr, file=sys.stderr)
            return r.returncode
        s = json.load(open(os.path.join(run_dir, "summary.json")))
        err = s["max_relative_error" if a.metric == "max" else "final_relative_error"]
        row = {"group": a.group or a.vary, "vary": a.vary, "value": v, "cells": s["cells"][0], "dx": s["spacing"][0],
               "dt": s["dt"], "steps": s["steps"], "error": err, "metric": f"{a.metric}_relative_error",
               "wall_seconds": round(s["wall_seconds"], 3)}
        rows.append(row)
        rate = ""
        if prev is not None:
            h0, h1 = (prev["dx"], row["dx"]) if a.vary == "cells" else (prev["dt"], row["dt"])
            rate = f"  rate {math.log(prev['error'] / err) / math.log(h0 / h1):.3f}"
        print(f"{a.group or a.vary} {a.vary}={v}: N={row['cells']} dx={row['dx']:.4g} dt={row['dt']:.4g} "
              f"steps={row['steps']} error={err:.4e} ({row['wall_seconds']} s){rate}", flush=True)
        prev = row
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        for r in rows:
            w.writerow({k: r[k] for k in fields})
    print("wrote", path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
