#!/usr/bin/env python3
# Plots `horizon bench scaling` CSV (paper Fig. 7): FFT and direct step time vs N, log-log, to a PNG.
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(csv_path, png_path):
    rows = list(csv.DictReader(open(csv_path)))
    n = [float(r["nodes"]) for r in rows]
    fft = [float(r["fft_min_s"]) for r in rows]
    d_meas = [(float(r["nodes"]), float(r["direct_min_s"])) for r in rows if r["direct_extrapolated"] == "0"]
    d_ext = [(float(r["nodes"]), float(r["direct_min_s"])) for r in rows if r["direct_extrapolated"] == "1"]
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.loglog(n, fft, "o-", label="FCBM-EC (FFT) step")
    if d_meas:
        ax.loglog(*zip(*d_meas), "s-", label="meshfree (direct) step, measured")
    if d_ext:
        ax.loglog(*zip(*d_ext), "s--", mfc="none", label="meshfree, extrapolated O(N·family)")
    ax.set_xlabel("N (nodes)")
    ax.set_ylabel("time per step (s, min of repeats)")
    ax.set_title("1D, fixed horizon (paper Fig. 7)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(png_path, dpi=120)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
