#!/usr/bin/env python3
"""Pictures of a bar run or study (Prudhomme & Diehl 2020, Figs. 8-17): error along the bar, convergence.

Usage: /usr/bin/python3 tools/plot_bar.py OUTPUT_DIR
Reads OUTPUT_DIR/summary.json, study.csv and the solution CSVs that `horizon run` wrote; writes PNGs there.
"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def fit_rate(h, e):
    pts = [(math.log(a), math.log(b)) for a, b in zip(h, e) if a > 0 and b > 0]
    if len(pts) < 2:
        return None
    n = len(pts)
    mx = sum(p[0] for p in pts) / n
    my = sum(p[1] for p in pts) / n
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx if sxx > 0 else None


def plot_solution(out, name, label, ax_u, ax_e):
    rows = read_csv(os.path.join(out, name))
    x = [float(r["x"]) for r in rows]
    ax_u.plot(x, [float(r["u"]) for r in rows], ".-", label=label)
    if "error" in rows[0]:
        ax_e.plot(x, [float(r["error"]) for r in rows], ".-", label=label)


def main(out):
    summary = json.load(open(os.path.join(out, "summary.json")))
    written = []
    if "runs" not in summary:  # single run
        fig, (ax_u, ax_e) = plt.subplots(1, 2, figsize=(11, 4))
        plot_solution(out, "solution.csv", summary["method"], ax_u, ax_e)
        rows = read_csv(os.path.join(out, "solution.csv"))
        if "u_exact" in rows[0]:
            ax_u.plot([float(r["x"]) for r in rows], [float(r["u_exact"]) for r in rows], "k--", label="exact")
        ax_u.set(xlabel="x", ylabel="u", title=f"{summary['method']}: n = {summary['n']}, m = {summary['m']}")
        ax_e.set(xlabel="x", ylabel="u_exact - u", title="error along the bar")
        ax_u.legend()
        fig.tight_layout()
        path = os.path.join(out, "solution.png")
        fig.savefig(path, dpi=120)
        written.append(path)
    else:
        study = read_csv(os.path.join(out, "study.csv"))
        methods = []
        for r in study:
            if r["method"] not in methods:
                methods.append(r["method"])
        vary = summary["study"]["vary"]
        # Error along the bar, one panel per method (Figs. 8-11, 13-14, 16-17).
        fig, axes = plt.subplots(1, len(methods), figsize=(5 * len(methods), 4), squeeze=False)
        for ax, method in zip(axes[0], methods):
            for r in study:
                if r["method"] == method:
                    label = f"{vary} = {float(r['value']):g}" if vary != "method" else method
                    plot_solution(out, r["solution_file"], f"{label} (n = {r['n']})", plt.figure().gca(), ax)
                    plt.close()
            ax.set(xlabel="x", ylabel="u_exact - u", title=f"error along the bar: {method.upper()}")
            ax.legend(fontsize=8)
        fig.tight_layout()
        path = os.path.join(out, "error_along_bar.png")
        fig.savefig(path, dpi=120)
        written.append(path)
        # Convergence in h with fitted rates.
        if study and study[0]["error"] != "" and len(study) > len(methods):
            fig, ax = plt.subplots(figsize=(6, 4.5))
            for method in methods:
                rs = [r for r in study if r["method"] == method and r["error"] not in ("", None)]
                h = [float(r["h"]) for r in rs]
                seen = []
                for key, style in (("error", "o-"), ("max_relative_error", "s--")):
                    e = [float(r[key]) for r in rs]
                    if not any(v > 0 for v in e) or e in seen:
                        continue
                    seen.append(e)
                    rate = fit_rate(h, e)
                    tag = "deck metric" if key == "error" else "E_n, i = 1..n"
                    ax.loglog(h, e, style, label=f"{method} ({tag}), rate {rate:.2f}" if rate else method)
            ax.set(xlabel="h", ylabel="error", title=f"convergence ({vary} varied)")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7)
            fig.tight_layout()
            path = os.path.join(out, "convergence.png")
            fig.savefig(path, dpi=120)
            written.append(path)
    for p in written:
        print(f"plot_bar: wrote {p}")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
