#!/usr/bin/env python3
"""Pictures of a `problem: diffusion` run (Jafarzadeh et al. 2021, Figs. 4, 8, 11, 12) or of a convergence series (Figs. 5, 6, 9).

Usage: /usr/bin/python3 tools/plot_diffusion.py OUTPUT_DIR [OUTPUT_DIR ...]
Reads what `horizon run` wrote (summary.json, field_*.csv in 1D, slice-<plane>-<step>.csv in 2D/3D, which need
`output.slices: true`, probes.csv) or the series.csv of tools/diffusion_series.py, and writes PNGs into the directory:
  1D  solution.png        u and u_exact along x at the output times, and the error (Fig. 4)
  2D  snapshots.png       u and its error at up to three output times (t = 1, 5, 15 when present: Fig. 8)
  3D  cross_sections.png  the two perpendicular mid-plane cross-sections at up to three output times (Fig. 11)
      reference.png       FCBM, the finite-difference reference and their difference on y = 0 (Fig. 12; `reference: fd`)
  all probes.png          u(t) at the probes
  series.csv: convergence.png  error against dx or dt with fitted slopes (Figs. 5, 6, 9)
No h5py needed: the HDF5 fields are for ParaView, the pictures come from the CSV files.
"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def columns(rows):
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def fit_rate(h, e):
    pts = [(math.log(a), math.log(b)) for a, b in zip(h, e) if a > 0 and b > 0]
    if len(pts) < 2:
        return None
    x = np.array([p[0] for p in pts])
    y = np.array([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


def pick_times(entries, wanted=None, count=3):
    """Output entries at the wanted times (nearest), else `count` spread over the run (t > 0 first)."""
    if not entries:
        return []
    times = sorted({e["t"] for e in entries})
    if wanted:
        sel = []
        for w in wanted:
            t = min(times, key=lambda s: abs(s - w))
            if abs(t - w) <= 0.05 * max(w, 1e-12) and t not in sel:
                sel.append(t)
        if len(sel) == len(wanted):
            return sel
    pos = [t for t in times if t > 0] or times
    if len(pos) <= count:
        return pos
    idx = np.linspace(0, len(pos) - 1, count).round().astype(int)
    return [pos[i] for i in idx]


def grid_of(cols, a, b, key):
    xs, ys = np.unique(cols[a]), np.unique(cols[b])
    z = np.full((len(ys), len(xs)), np.nan)
    ix = np.searchsorted(xs, cols[a])
    iy = np.searchsorted(ys, cols[b])
    z[iy, ix] = np.where(cols["in_omega"] > 0.5, cols[key], np.nan)
    return xs, ys, z


def show(ax, fig, xs, ys, z, title, cmap="viridis", sym=False):
    kw = {}
    if sym:
        m = np.nanmax(np.abs(z)) if np.isfinite(z).any() else 1.0
        kw = {"vmin": -m, "vmax": m}
    im = ax.pcolormesh(xs, ys, np.ma.masked_invalid(z), shading="nearest", cmap=cmap, **kw)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    fig.colorbar(im, ax=ax, shrink=0.8)


def slices(summary, plane):
    return [e for e in summary.get("outputs", []) if e.get("plane") == plane]


def plot_1d(out, summary, written):
    fields = [e for e in summary.get("outputs", []) if e["file"].startswith("field_")]
    if not fields:
        return
    times = pick_times(fields, count=4)
    fig, (ax_u, ax_e) = plt.subplots(1, 2, figsize=(11, 4))
    for e in fields:
        if e["t"] not in times:
            continue
        c = columns(read_csv(os.path.join(out, e["file"])))
        om = c["in_omega"] > 0.5
        ax_u.plot(c["x"][om], c["u"][om], ".", ms=3, label=f"FCBM t = {e['t']:.4g}")
        if "u_exact" in c:
            ax_u.plot(c["x"][om], c["u_exact"][om], "k-", lw=0.8)
            ax_e.plot(c["x"][om], c["error"][om], "-", label=f"t = {e['t']:.4g}")
    ax_u.set(xlabel="x", ylabel="u", title=f"N = {summary['cells'][0]}, dt = {summary['dt']:.3g} (lines: exact)")
    ax_e.set(xlabel="x", ylabel="u - u_exact", title="error")
    ax_u.legend(fontsize=8)
    ax_e.legend(fontsize=8)
    fig.tight_layout()
    written.append(os.path.join(out, "solution.png"))
    fig.savefig(written[-1], dpi=120)
    plt.close(fig)


def plot_2d(out, summary, written):
    entries = slices(summary, "xy")
    if not entries:
        print(f"{out}: no slice-xy-*.csv (run with output.slices=true for pictures)")
        return
    times = pick_times(entries, wanted=[1, 5, 15])
    chosen = [e for e in entries if e["t"] in times]
    has_err = "error" in read_csv(os.path.join(out, chosen[0]["file"]))[0]
    rows = 2 if has_err else 1
    fig, axes = plt.subplots(rows, len(chosen), figsize=(4.2 * len(chosen), 3.8 * rows), squeeze=False)
    for k, e in enumerate(chosen):
        c = columns(read_csv(os.path.join(out, e["file"])))
        show(axes[0][k], fig, *grid_of(c, "x", "y", "u"), f"u, t = {e['t']:.4g}")
        if has_err:
            xs, ys, z = grid_of(c, "x", "y", "error")
            show(axes[1][k], fig, xs, ys, np.abs(z), f"|u - u_exact|, t = {e['t']:.4g} (max {np.nanmax(np.abs(z)):.2e})",
                 cmap="magma")
    fig.tight_layout()
    written.append(os.path.join(out, "snapshots.png"))
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)


def plot_3d(out, summary, written):
    xz, yz = slices(summary, "xz"), slices(summary, "yz")
    if not xz:
        print(f"{out}: no slice-xz-*.csv (run with output.slices=true for pictures)")
        return
    times = pick_times(xz, wanted=[0.1, 0.3, 1.0])
    fig, axes = plt.subplots(len(times), 2, figsize=(9, 3.9 * len(times)), squeeze=False)
    for k, t in enumerate(times):
        for col, (entries, a, b) in enumerate(((xz, "x", "z"), (yz, "y", "z"))):
            e = next(e for e in entries if e["t"] == t)
            c = columns(read_csv(os.path.join(out, e["file"])))
            other = "y" if a == "x" else "x"
            show(axes[k][col], fig, *grid_of(c, a, b, "u"), f"u on {other} = {e['at']:.3g}, t = {t:.4g}", cmap="jet")
            axes[k][col].set(xlabel=a, ylabel=b)
    fig.tight_layout()
    written.append(os.path.join(out, "cross_sections.png"))
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)
    if "reference" not in summary:
        return
    hist = {r["step"]: r for r in summary["reference"]["history"]}
    chosen = [e for e in xz if e["t"] in times]
    fig, axes = plt.subplots(len(chosen), 3, figsize=(13, 3.9 * len(chosen)), squeeze=False)
    for k, e in enumerate(chosen):
        c = columns(read_csv(os.path.join(out, e["file"])))
        if "u_fd" not in c:
            continue
        show(axes[k][0], fig, *grid_of(c, "x", "z", "u"), f"FCBM, t = {e['t']:.4g}", cmap="jet")
        show(axes[k][1], fig, *grid_of(c, "x", "z", "u_fd"), "local FD reference", cmap="jet")
        xs, zs, d = grid_of(c, "x", "z", "difference")
        scale = np.nanmax(np.abs(grid_of(c, "x", "z", "u_fd")[2]))
        s = hist.get(e["step"], {}).get("section", {})
        show(axes[k][2], fig, xs, zs, np.abs(d) / scale,
             f"|FCBM - FD| / max|FD|: mean {s.get('mean', float('nan')):.3g}, max {s.get('max', float('nan')):.3g}",
             cmap="magma")
    fig.tight_layout()
    written.append(os.path.join(out, "reference.png"))
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)


def plot_probes(out, summary, written):
    path = os.path.join(out, "probes.csv")
    if not os.path.exists(path):
        return
    c = columns(read_csv(path))
    fig, ax = plt.subplots(figsize=(6, 4))
    for p, pr in enumerate(summary.get("probes", [])):
        ax.plot(c["t"], c[f"u{p}"], label=f"x = {pr['x']}")
    ax.set(xlabel="t", ylabel="u", title="probes")
    ax.legend(fontsize=8)
    fig.tight_layout()
    written.append(os.path.join(out, "probes.png"))
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)


def plot_series(out, written):
    rows = read_csv(os.path.join(out, "series.csv"))
    vary = rows[0]["vary"]
    xkey = "dx" if vary == "cells" else "dt"
    groups = []
    for r in rows:
        if r["group"] not in groups:
            groups.append(r["group"])
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for gname in groups:
        sel = [r for r in rows if r["group"] == gname]
        h = [float(r[xkey]) for r in sel]
        e = [float(r["error"]) for r in sel]
        rate = fit_rate(h, e)
        ax.loglog(h, e, "o-", label=f"{gname} (slope {rate:.2f})" if rate is not None else gname)
    h = np.array([float(r[xkey]) for r in rows])
    ax.set(xlabel="dx" if xkey == "dx" else "dt", ylabel=rows[0].get("metric", "error"),
           title=f"convergence in {xkey}")
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    written.append(os.path.join(out, "convergence.png"))
    fig.savefig(written[-1], dpi=120)
    plt.close(fig)


def main(dirs):
    if not dirs:
        print(__doc__)
        return 2
    for out in dirs:
        written = []
        if os.path.exists(os.path.join(out, "series.csv")):
            plot_series(out, written)
        if os.path.exists(os.path.join(out, "summary.json")):
            summary = json.load(open(os.path.join(out, "summary.json")))
            {1: plot_1d, 2: plot_2d, 3: plot_3d}[summary["dimension"]](out, summary, written)
            plot_probes(out, summary, written)
        if not written:
            print(f"{out}: nothing to plot (no summary.json or series.csv)", file=sys.stderr)
            return 1
        for w in written:
            print("wrote", w)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
