#!/usr/bin/env python3
# Collects `make bench` outputs (out/bench/*.json, micro.json, time -v logs) into a docs/benchmarks.md-ready markdown file.
import glob
import json
import os
import re
import subprocess
import sys


def sh(cmd):
    try:
        return subprocess.run(cmd, shell=True, capture_output=True, text=True, timeout=30).stdout.strip()
    except Exception:
        return ""


def load(path):
    try:
        return json.load(open(path))
    except Exception:
        return None


def ms(x):
    return f"{1e3 * x:.2f}"


def main(d):
    out = []
    out.append("## Measured by `make bench`\n")
    out.append(f"Load average at report time: `{sh('cat /proc/loadavg')}` (an idle 2-core machine reads < 0.3).\n")
    out.append("### Machine\n")
    out.append("```\n" + sh("lscpu | grep -E 'Model name|^CPU\\(s\\)|Thread|MHz|L1d|L2|L3'") + "\n" + sh("free -g") + "\n```\n")
    fftw = sh("dpkg-query -W -f='${Package} ${Version}; ' libfftw3-double3 libfftw3-single3")
    steps = sorted(glob.glob(os.path.join(d, "step_*.json")))
    built = (load(steps[0]) or {}).get("machine", {}).get("fftw", "") if steps else ""
    out.append(f"FFTW: `{fftw.strip()}` (fftw_version: `{built}`)\n")
    if steps:
        out.append("### FCBM step vs raw FFT pair (3D cube, in-place r2c + c2r on the same buffer)\n")
        out.append("| cells | precision | threads | step min ms | step median ms | FFT pair min ms | FFT pair median ms | step_over_fft (min) | step_over_fft (median) | target ≤ 1.3 | projected 18,182 steps (min) |")
        out.append("|---|---|---|---|---|---|---|---|---|---|---|")
        for p in steps:
            j = load(p)
            if not j:
                continue
            m = j["machine"]
            r = j["step_over_fft"]["min"]
            out.append(f"| {j['cells']}³ | {m['precision']} | {m['threads']} | {ms(j['step']['min_s'])} | {ms(j['step']['median_s'])} | "
                       f"{ms(j['fft_pair']['min_s'])} | {ms(j['fft_pair']['median_s'])} | {r:.3f} | {j['step_over_fft']['median']:.3f} | "
                       f"{'met' if r <= 1.3 else 'NOT met'} | {j.get('paper_run', {}).get('projected_minutes', float('nan')):.2f} |")
        out.append("")
    dirs = sorted(glob.glob(os.path.join(d, "direct_*.json")))
    if dirs:
        out.append("### Direct (meshfree neighbour list) vs FFT step, same grid and horizon\n")
        out.append("| cells | m | family | FFT step min ms | direct step min ms | direct / FFT |")
        out.append("|---|---|---|---|---|---|")
        ext = None
        for p in dirs:
            j = load(p)
            if not j:
                continue
            out.append(f"| {j['cells']}³ | {j['m']:.2f} | {j['family']} | {ms(j['fft_step']['min_s'])} | {ms(j['direct_step']['min_s'])} | {j['direct_over_fft']['min']:.1f} |")
            if j.get("cells") == 128 and "extrapolation" in j:
                ext = j["extrapolation"]
        out.append("")
        if ext:
            out.append("Extrapolated to the paper's Table 1 sizes (direct ∝ N·family, FFT ∝ N log₂N, constants from the 128³ run):\n")
            out.append("| N | m | family | direct step s | FFT step s | direct / FFT | direct to t=1 | FFT to t=1 |")
            out.append("|---|---|---|---|---|---|---|---|")
            for e in ext:
                tag = " (measured)" if e["measured"] else ""
                out.append(f"| {e['nodes']:.3g} | {e['m']:.1f} | {e['family']:.0f} | {e['direct_step_s']:.3g} | {e['fft_step_s']:.3g} | "
                           f"{e['direct_over_fft']:.0f}{tag} | {e['direct_to_t1_hours']:.3g} h | {e['fft_to_t1_hours']:.3g} h |")
            out.append("")
    sc = load(os.path.join(d, "scaling_1d.json"))
    if sc:
        out.append("### 1D scaling at fixed δ (paper Fig. 7; `*` = direct extrapolated as O(N·family))\n")
        out.append("| N | m | FFT step min ms | direct step min ms | direct / FFT |")
        out.append("|---|---|---|---|---|")
        for r in sc["rows"]:
            star = "*" if r["direct_extrapolated"] else ""
            out.append(f"| {r['cells']} | {r['m']:.1f} | {1e3 * r['fft_min_s']:.4f} | {1e3 * r['direct_min_s']:.4f}{star} | {r['direct_over_fft']:.2f} |")
        out.append(f"\nCrossover (direct slower than FFT from) N = {sc['crossover_cells']}; ratio at N = 2²⁰: "
                   f"{sc.get('ratio_at_2_20', float('nan')):.0f}. Plot: `scaling_1d.png`.\n")
    runs = sorted(glob.glob(os.path.join(d, "cube_*.time")))
    if runs:
        out.append("### 3D cube example at 128³ (paper's Euler, dt = 5.5e-5), `horizon run` under `/usr/bin/time -v`\n")
        out.append("| run | steps | wall s | steps/s | projected 18,182 steps (min) | target | max RSS MB | bytes/node |")
        out.append("|---|---|---|---|---|---|---|---|")
        for p in runs:
            name = os.path.basename(p)[:-5]
            txt = open(p).read()
            rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", txt)
            s = load(os.path.join(d, name, "summary.json"))
            if not s or not rss:
                continue
            rss_b = int(rss.group(1)) * 1024.0
            proj = 18182 / s["steps_per_second"] / 60
            target = 2.0 if s.get("precision") == "float" else 3.0
            out.append(f"| {name} ({s.get('precision', 'double')}, {s['threads']} thr) | {s['steps']} | {s['wall_seconds']:.1f} | "
                       f"{s['steps_per_second']:.1f} | {proj:.2f} | < {target:.0f} min: {'met' if proj < target else 'NOT met'} | "
                       f"{rss_b / 1e6:.1f} | {rss_b / 2097152:.1f} |")
        out.append("")
    micro = load(os.path.join(d, "micro.json"))
    if micro:
        out.append("### Google Benchmark micro-benchmarks (`build/<preset>/bench/horizon_bench`)\n")
        out.append("| benchmark | real time | CPU time | unit |")
        out.append("|---|---|---|---|")
        for b in micro["benchmarks"]:
            out.append(f"| {b['name']} | {b['real_time']:.3f} | {b['cpu_time']:.3f} | {b['time_unit']} |")
        out.append("")
    text = "\n".join(out) + "\n"
    open(os.path.join(d, "benchmarks.md"), "w").write(text)
    sys.stdout.write(text)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/bench")
