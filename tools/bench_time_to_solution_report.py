#!/usr/bin/env python3
"""Table and work-precision plot of tools/bench_time_to_solution.sh (issue 17): OUTDIR/table.md, work_precision.png.
With OUTDIR/exact (EXACT_REF=1: the exponential integrator, exact in time to ~1e-8) a column against it and a line on
the RKL2 reference's own time error."""
import json
import os
import sys

import numpy as np

TIMES = (0.05, 0.1, 0.2, 0.5, 1.0)
GOAL_PROBE, GOAL_MEAN = 3e-4, 1.5e-4  # issue 17's accuracy criterion


def completed(d):
    """A run that finished (an interrupted one writes its summary too)."""
    f = os.path.join(d, "summary.json")
    return os.path.isfile(f) and json.load(open(f)).get("status") == "completed"


def load(d):
    s = json.load(open(os.path.join(d, "summary.json")))
    a = np.genfromtxt(os.path.join(d, "probes.csv"), delimiter=",", names=True)
    return s, a


def probe_error(a, ra, t_end=1.0):
    """max over TIMES <= t_end and probes of |a - ra| (both interpolated in t)."""
    probes = [n for n in a.dtype.names if n not in ("step", "t")]
    err = 0.0
    for T in TIMES:
        if T > t_end + 1e-12:
            continue
        for n in probes:
            err = max(err, abs(np.interp(T, a["t"], a[n]) - np.interp(T, ra["t"], ra[n])))
    return err


def main(out):
    rs, ra = load(os.path.join(out, "ref"))
    # quarter rows: their own reference (the same nodes; its probes equal the full reference's to round-off, its
    # mean_u is over the quarter's Omega nodes)
    qref = os.path.join(out, "ref-quarter")
    qs, qa = load(qref) if completed(qref) else (rs, ra)
    exact = completed(os.path.join(out, "exact"))
    es, ea = load(os.path.join(out, "exact")) if exact else (None, None)
    rows = []
    for name in sorted(os.listdir(out)):
        if not name.startswith("run_") or "@" in name or not completed(os.path.join(out, name)):
            continue
        s, a = load(os.path.join(out, name))
        parts = name[4:].split("_")  # run_<integrator>_<precision>_t<threads>[_r<rtol>]
        integ, prec, th = parts[0], parts[1], int(parts[2][1:])
        default = {"bdf2": "5e-4", "base-bdf2": "5e-4", "bdf2-lift": "5e-3", "base-bdf2-lift": "5e-3",
                   "bdf2-lift-times": "1.2e-2", "base-bdf2-lift-times": "1.2e-2", "bdf2-lift-times-rms": "2.5e-3",
                   "bdf2-lift-times-periodic": "1.2e-2", "rkl2": "1e-3", "base-bdf2-lift-times-passive": "1.2e-2",
                   "quarter-lift-times": "8e-3", "quarter-lift-times-rms": "2.5e-3", "quarter-lift-times-nowisdom": "8e-3"}
        rtol = parts[3][1:] if len(parts) > 3 else default.get(integ, "—")
        t_end = float(a["t"][-1])
        quarter = integ.startswith("quarter")
        err = probe_error(a, qa if quarter else ra, t_end)
        err_exact = probe_error(a, ea, t_end) if exact else None
        sol = s.get("solver", {})
        pairs = s.get("operator_applies", s["steps"]) + sol.get("krylov_iterations_total", 0) + sol.get("linear_solves", 0)
        wall = s["wall_seconds"]
        extrap = t_end < 1.0 - 1e-9
        if extrap:  # Euler to EULER_T: wall and pairs extrapolated in steps to t = 1
            f = 1.0 / t_end
            wall, pairs = wall * f, int(round(pairs * f))
        dmean = None if extrap else abs(s["mean_u"] - (qs if quarter else rs)["mean_u"])
        dbl = s.get("step_cost", {}).get("operator_applies_double")
        reps = sorted(json.load(open(os.path.join(out, n, "summary.json")))["wall_seconds"]
                      for n in os.listdir(out) if n.startswith(name + "@") and completed(os.path.join(out, n)))
        pf = os.path.join(out, name, "process_seconds.txt")  # the whole `horizon run` (setup included), when recorded
        proc = None if extrap or not os.path.isfile(pf) else float(open(pf).read())
        rows.append(dict(name=name, integ=integ, prec=prec, th=th, steps=s["steps"], pairs=pairs, wall=wall, err=err,
                         dmean=dmean, extrap=extrap, dbl=dbl, rtol=rtol, err_exact=err_exact, reps=reps, proc=proc))
    euler = next((r for r in rows if r["integ"] == "euler"), None)
    lines = ["| run | integrator | rtol | precision | threads | steps | FFT pairs | wall s | process s | max probe diff | \\|Δ mean_u\\| | "
             "goal accuracy? | vs Euler (2 thr) | vs exact | notes |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (r["th"], r["wall"])):
        ok = r["err"] <= GOAL_PROBE and (r["dmean"] is None or r["dmean"] <= GOAL_MEAN)
        sp = f"{euler['wall'] / r['wall']:.1f}×" if euler else "—"
        note = ""
        if r["extrap"]:
            note = "wall and pairs extrapolated in steps from the run to t_final < 1"
        elif r["prec"] == "float" and r["dbl"] is not None:
            note = f"{r['dbl']} of the operator applies in double (explicit start, forcing)" if r["dbl"] else ""
        if len(r["reps"]) > 1:  # REPEAT: the fastest of interleaved repetitions
            note += ("; " if note else "") + "fastest of " + " / ".join(f"{w:.2f}" for w in r["reps"]) + " s"
        label = "base" if r["integ"].startswith("base-") else "this tree"
        dm = "—" if r["dmean"] is None else f"{r['dmean']:.1e}"
        lines.append(f"| {label} | {r['integ'].replace('base-', '')} | {r['rtol']} | {r['prec']} | {r['th']} | {r['steps']} | "
                     f"{r['pairs']} | {r['wall']:.2f} | {'—' if r['proc'] is None else format(r['proc'], '.2f')} | {r['err']:.2e} | {dm} | {'yes' if ok else 'no'} | {sp} | "
                     f"{'—' if r['err_exact'] is None else format(r['err_exact'], '.2e')} | {note} |")
    if exact:
        lines += ["", f"Reference (RKL2 dt 1e-3, {rs['wall_seconds']:.1f} s) against the exponential integrator "
                  f"(degree {es['solver']['rational_degree']}, GMRES residual ≤ {es['solver']['krylov_max_relative_residual']:.1e}, "
                  f"{es['wall_seconds']:.1f} s): max probe difference {probe_error(ra, ea):.2e}, "
                  f"|Δ mean_u| {abs(rs['mean_u'] - es['mean_u']):.1e}."]
    open(os.path.join(out, "table.md"), "w").write("\n".join(lines) + "\n")
    print("\n".join(lines))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    fig, ax = plt.subplots(figsize=(10, 5.2))
    series = {}
    for r in rows:
        series.setdefault((r["integ"], r["prec"], r["th"]), []).append(r)
    for (integ, prec, th), rs in sorted(series.items()):
        rs.sort(key=lambda r: r["proc"] or r["wall"])
        c = {"euler": "k", "bdf2": "C0", "bdf2-lift": "C1", "rkl2": "C2", "base-bdf2": "C3", "bdf2-lift-times": "C5",
             "base-bdf2-lift": "C6", "base-bdf2-lift-times": "C7",
             "bdf2-lift-times-rms": "C8", "bdf2-lift-times-periodic": "C9", "quarter-lift-times": "m",
             "quarter-lift-times-rms": "y", "quarter-lift-times-nowisdom": "c", "base-bdf2-lift-times-passive": "olive"}.get(integ, "C4")
        ls = "-" if th == 2 else "--"
        ax.loglog([r["proc"] or r["wall"] for r in rs], [r["err"] for r in rs], ls, marker="o" if prec == "double" else "s",
                  color=c, mfc=c if prec == "double" else "none", ms=7,
                  label=f"{integ.replace('base-', 'base ')} {prec}, {th} thread{'s' if th > 1 else ''}")
    ax.axhline(GOAL_PROBE, ls=":", color="gray")
    ax.axvline(3.0, ls=":", color="gray")
    ax.set_xlabel("wall time, s (the whole `horizon run`; Euler: its time loop, extrapolated)")
    ax.set_ylabel("max probe difference vs RKL2 dt 1e-3")
    ax.set_title("3D cube 128³, t = 0 → 1 (dotted: issue 17's 3e-4 and 3 s)", fontsize=9)
    ax.legend(fontsize=6, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    fig.savefig(os.path.join(out, "work_precision.png"), dpi=120)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/bench/time-to-solution")
