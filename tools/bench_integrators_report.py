#!/usr/bin/python3
"""Time-to-accuracy table + plot for tools/bench_integrators.sh (reads OUTDIR/*/summary.json, probes.csv, slices)."""
import glob, json, os, sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

out = sys.argv[1]
TIMES = [0.05, 0.1, 0.2, 0.5]


def load(d):
    s = json.load(open(os.path.join(d, "summary.json")))
    p = os.path.join(d, "probes.csv")
    pr = np.loadtxt(p, delimiter=",", skiprows=1) if os.path.exists(p) else None
    return s, pr


def final_slices(d, s):
    last = {}
    for o in s.get("outputs", []):
        if "plane" in o:
            last[o["plane"]] = o["file"]
    res = {}
    for pl, f in last.items():
        a = np.loadtxt(os.path.join(d, f), delimiter=",", skiprows=1)
        res[pl] = a  # columns x, z, u, in_omega
    return res


def sample(pr):
    t = pr[:, 1]
    rows = [np.array([np.interp(tt, t, pr[:, j]) for j in range(2, pr.shape[1])]) for tt in TIMES]
    rows.append(pr[-1, 2:])
    return np.array(rows)  # (times + final) x probes


def info(s):
    """operator applies, FFT pairs (applies + preconditioner applies), notes"""
    sol = s.get("solver", {})
    applies = sol.get("operator_applies", s["steps"])  # Euler: one apply per step
    ffts = applies
    extra = ""
    if "rkl2_stages_mean" in sol:
        extra = f"s {sol['rkl2_stages_mean']:.1f} mean / {sol['rkl2_stages']} max"
    elif "rkl2_stages" in sol:
        extra = f"s = {sol['rkl2_stages']}"
    if "krylov_iterations_mean" in sol:
        extra = f"GMRES {sol['krylov_iterations_mean']:.1f} mean / {sol['krylov_iterations_max']} max"
        ffts = applies + sol["krylov_iterations_total"] + sol["linear_solves"]  # + one M^-1 per iteration and per solve
    if "rejected_steps" in sol:
        extra += f", {sol['rejected_steps']} rejected"
    if "dt_min" in sol:
        extra += f", h {sol['dt_min']:.1e}..{sol['dt_max']:.1e}"
    return applies, ffts, extra


def label(name, s):
    integ = s["integrator"]
    if "_rtol" in name:
        rt = name.split("_rtol")[1]
        return integ + " (adaptive)", f"rtol {rt}, atol {float(rt) * 1e-2:g}"
    dt = name.split("_")[2]
    if "tol1e-6" in name:
        dt += ", GMRES tol 1e-6"
    return integ, "dt " + dt


def meta_value(key, default=None):
    """value of `key: value` in meta.txt (a line may hold several `key: value` fields separated by ';')"""
    try:
        for line in open(os.path.join(out, "meta.txt")):
            if line.startswith(key + ":"):
                return line.split(":", 1)[1].split(" (")[0].strip() if key == "binary" else line.split(":", 1)[1].split(";")[0].strip()
            for field in line.split(";"):
                k, _, v = field.partition(":")
                if k.strip() == key and key != "binary":
                    return v.strip()
    except OSError:
        pass
    return default


lines = []
# ---------------- 3D ----------------
ref_kind = meta_value("reference") or next((k for k in ("euler", "rkl2", "bdf2")
                                             if os.path.exists(os.path.join(out, "ref_euler_dt4" if k == "euler" else "ref_" + k))), "euler")
ref_d = os.path.join(out, "ref_euler_dt4" if ref_kind == "euler" else "ref_" + ref_kind)
eul_d = os.path.join(out, "3d_euler_5.5e-5")
EULER_STEPS_T1 = 18182  # ceil(1 / 5.5e-5): the paper's run to t = 1
rows3 = []
if os.path.exists(ref_d) and os.path.exists(eul_d):
    sr, pr_r = load(ref_d)
    se, pr_e = load(eul_d)
    sl_r = final_slices(ref_d, sr)
    if ref_kind == "euler":
        ref = (4 * sample(pr_r) - sample(pr_e)) / 3
        sl_e = final_slices(eul_d, se)
        sl_ref = {k: (4 * sl_r[k][:, 2] - sl_e[k][:, 2]) / 3 for k in sl_r}
        mean_ref = (4 * sr["mean_u"] - se["mean_u"]) / 3
        ref_text = "Richardson-extrapolated forward Euler (4 u(dt/4) - u(dt))/3, dt = 5.5e-5"
    else:
        ref = sample(pr_r)
        sl_ref = {k: sl_r[k][:, 2] for k in sl_r}
        mean_ref = sr["mean_u"]
        ref_text = ("adaptive RKL2" if ref_kind == "rkl2" else "adaptive BDF2 (solver.tol 1e-10)") + ", rtol 1e-6, atol 1e-8"
    for d in sorted(glob.glob(os.path.join(out, "3d_*"))):
        if not os.path.exists(os.path.join(d, "summary.json")) or ".r" in os.path.basename(d):
            continue
        s, pr = load(d)
        name = os.path.basename(d)
        t_end = pr[-1, 1]
        ok_t = [i for i, tt in enumerate(TIMES) if tt <= t_end + 1e-9]
        smp = sample(pr)
        e_tr = np.max(np.abs(smp[ok_t] - ref[ok_t]))
        full = t_end >= 1 - 1e-9
        wall = s["wall_seconds"]
        note = ""
        if full:
            e_fin = np.max(np.abs(smp[-1] - ref[-1]))
            sl = final_slices(d, s)
            e_sl = max(np.max(np.abs((sl[k][:, 2] - sl_ref[k]) * (sl[k][:, 3] > 0))) for k in sl)
            e_mean = abs(s["mean_u"] - mean_ref)
        else:
            e_fin = e_sl = e_mean = float("nan")
            note = f"run to t = {t_end:g} ({s['steps']} steps, {wall:.1f} s), wall extrapolated to {EULER_STEPS_T1} steps; error at t <= {t_end:g}"
            wall = wall * EULER_STEPS_T1 / s["steps"]
        applies, ffts, extra = info(s)
        if not full:
            applies = ffts = EULER_STEPS_T1
        integ, par = label(name, s)
        steps = s.get("solver", {}).get("accepted_steps", s["steps"] if full else EULER_STEPS_T1)
        rows3.append(dict(name=name, integ=integ, par=par, steps=steps, applies=applies, ffts=ffts, wall=wall,
                          e_tr=e_tr, e_fin=e_fin, e_sl=e_sl, e_mean=e_mean, extra="; ".join(x for x in (extra, note) if x)))
    e_eu = next(r for r in rows3 if r["name"] == "3d_euler_5.5e-5")
    fmt = lambda v, f: "—" if v != v else format(v, f)
    lines.append(f"3D cube {se['cells'][0]}^3, nu = 10, t = 0 -> 1, 1 thread; reference: {ref_text}; {meta_value('binary', '')}")
    lines.append("")
    lines.append("| integrator | dt / tolerance | steps | operator applies | FFT pairs | wall s | max probe error t ≤ 0.5 | max probe error t = 1 | max slice error t = 1 | \\|Δ mean_u\\| t = 1 | speed-up vs Euler (wall) | equal-or-better accuracy (t ≤ 0.5)? | notes |")
    lines.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows3:
        ok = r["e_tr"] <= e_eu["e_tr"] * 1.0000001
        lines.append(f"| {r['integ']} | {r['par']} | {r['steps']} | {r['applies']} | {r['ffts']} | {r['wall']:.2f} | {r['e_tr']:.2e} | {fmt(r['e_fin'], '.1e')} | {fmt(r['e_sl'], '.1e')} | {fmt(r['e_mean'], '.1e')} | "
                     f"{e_eu['wall']/r['wall']:.1f}× | {'—' if r is e_eu else ('yes' if ok else 'no')} | {r['extra']} |")
    best = [r for r in rows3 if r["e_tr"] <= e_eu["e_tr"] and r["name"] != e_eu["name"]]
    if best:
        b = min(best, key=lambda r: r["wall"])
        lines.append("")
        lines.append(f"Best at equal-or-better transient accuracy: {b['integ']} {b['par']}: {b['wall']:.2f} s vs Euler {e_eu['wall']:.2f} s = **{e_eu['wall']/b['wall']:.1f}×** "
                     f"(errors {b['e_tr']:.2e} vs {e_eu['e_tr']:.2e})")
    lines.append("")
# ---------------- 2D ----------------
rows2 = []
for d in sorted(glob.glob(os.path.join(out, "2d_*"))):
    if not os.path.exists(os.path.join(d, "summary.json")) or ".r" in os.path.basename(d):
        continue
    s, _ = load(d)
    name = os.path.basename(d)
    applies, _, extra = info(s)
    rows2.append(dict(name=name, integ=s["integrator"], par="dt " + name.split("_")[2], steps=s["steps"], applies=applies,
                      wall=s["wall_seconds"], err=s["max_relative_error"], fin=s["final_relative_error"], extra=extra))
if rows2:
    e2 = next(r for r in rows2 if r["name"] == "2d_euler_1e-2")
    lines.append("2D nonlinear example, N = 128², t = 0 -> 5, error = summary max_relative_error against the exact solution, 1 thread")
    lines.append("")
    lines.append("| integrator | dt | steps | operator applies | wall s | max relative error | final relative error | speed-up vs Euler dt 0.01 | equal-or-better accuracy? | notes |")
    lines.append("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows2:
        ok = r["err"] <= e2["err"] * 1.0000001
        lines.append(f"| {r['integ']} | {r['par']} | {r['steps']} | {r['applies']} | {r['wall']:.3f} | {r['err']:.4e} | {r['fin']:.4e} | {e2['wall']/r['wall']:.1f}× | {'—' if r is e2 else ('yes' if ok else 'no')} | {r['extra']} |")
    lines.append("")
open(os.path.join(out, "table.md"), "w").write("\n".join(lines) + "\n")
print("\n".join(lines))

fig, axs = plt.subplots(1, 2, figsize=(12, 4.8))
if rows3:
    ax = axs[0]
    for integ in sorted({r["integ"] for r in rows3}):
        rr = sorted([r for r in rows3 if r["integ"] == integ], key=lambda r: r["wall"])
        ax.loglog([r["wall"] for r in rr], [r["e_tr"] for r in rr], "o-", label=integ)
        for r in rr:
            ax.annotate(r["par"].replace("dt ", "").split(",")[0], (r["wall"], r["e_tr"]), fontsize=7)
    ax.axhline(e_eu["e_tr"], color="gray", ls=":", lw=1)
    ax.set_xlabel("wall s (1 thread)"); ax.set_ylabel("max |u - u_ref| at probes, t = 0.05..0.5")
    ax.set_title(f"3D cube {se['cells'][0]}^3 to t = 1 (dotted: Euler's error)"); ax.grid(True, which="both", alpha=.3); ax.legend()
if rows2:
    ax = axs[1]
    for integ in sorted({r["integ"] for r in rows2}):
        rr = sorted([r for r in rows2 if r["integ"] == integ], key=lambda r: r["wall"])
        ax.loglog([r["wall"] for r in rr], [r["err"] for r in rr], "o-", label=integ)
        for r in rr:
            ax.annotate(r["par"].replace("dt ", ""), (r["wall"], r["err"]), fontsize=7)
    ax.set_xlabel("wall s (1 thread)"); ax.set_ylabel("max relative error vs exact")
    ax.set_title("2D nonlinear 128² to t = 5"); ax.grid(True, which="both", alpha=.3); ax.legend()
fig.tight_layout(); fig.savefig(os.path.join(out, "time_to_accuracy.png"), dpi=120)
print("wrote", os.path.join(out, "table.md"), os.path.join(out, "time_to_accuracy.png"))
