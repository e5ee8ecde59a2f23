#!/usr/bin/env python3
"""Runs the bar example decks and prints the Prudhomme & Diehl (2020) tables: paper value, Horizon under the
paper's convention, Horizon under the stated definition. Usage: tools/bar_paper_tables.py HORIZON_BINARY OUTDIR
The markdown it prints is what docs/paper-prudhomme-diehl-2020.md holds."""
import json
import os
import subprocess
import sys

H, OUT = sys.argv[1], sys.argv[2]

# (table, deck for the paper's convention, deck for the stated definition, key of the stated value, columns)
# columns: method -> printed values, in run order.
TABLES = [
    ("Table 1 (quadratic, f_b = 1, m = 2)", "bar-quadratic-delta-convergence/deck.yaml", None, "max_relative_error",
     {"llem": ["0", "0", "0", "0"], "edm": ["0.05098", "0.02443", "0.01202", "0.00596"], "vhm": ["0", "0", "0", "0"]}),
    ("Table 2 (cubic, f_b = x, m = 2)", "bar-cubic-delta-convergence/deck.yaml", None, "max_relative_error",
     {"llem": ["0.01481", "0.00379", "0.00096", "0.00024"], "edm": ["0.02774", "0.01764", "0.00983", "0.00517"],
      "vhm": ["0.01481", "0.00379", "0.00096", "0.00024"]}),
    ("Table 3 (quartic, f_b = x^2, m = 2)", "bar-quartic-delta-convergence/deck.yaml", None, "max_relative_error",
     {"llem": ["0.03226", "0.00891", "0.00233", "0.00060"], "edm": ["0.00663", "0.01267", "0.00889", "0.00511"],
      "vhm": ["0.03617", "0.01085", "0.00294", "0.00076"]}),
    ("Table 4 (quartic, EDM corrections, m = 2)", "bar-edm-correction/deck.yaml", None, "max_relative_error",
     {"edm": ["0.00889", "0.00511", "0.00273", "0.00141"], "edm1": ["0.00105", "0.00092", "0.00056", "0.00030"],
      "edm2": ["0.00177", "0.00045", "0.00011", "2.82455e-5"]}),
    ("Table 5 (VHM m-convergence, delta = 1/4)", "bar-quartic-m-convergence-delta-0.25/deck.yaml",
     "bar-quartic-m-convergence-delta-0.25/deck-eq37.yaml", "max_relative_error",
     {"vhm": ["0.00807", "0.00175", "0.00041"]}),
    ("Table 6 (VHM m-convergence, delta = 1/8)", "bar-quartic-m-convergence-delta-0.125/deck.yaml",
     "bar-quartic-m-convergence-delta-0.125/deck-eq37.yaml", "max_relative_error",
     {"vhm": ["0.00212", "0.00050", "7.28043e-5"]}),
    ("Table 7 (steep gradient, eps = 0.1, m = 2)", "bar-steep-gradient-eps-0.1/deck.yaml",
     "bar-steep-gradient-eps-0.1/deck-stated.yaml", "max_absolute_error",
     {"llem": ["0.33801", "0.09258", "0.02421", "0.00618", "0.00155"],
      "vhm": ["0.41703", "0.11686", "0.03086", "0.00788", "0.00197"]}),
    ("Table 8 (steep gradient, eps = 0.01, m = 2)", "bar-steep-gradient-eps-0.01/deck.yaml",
     "bar-steep-gradient-eps-0.01/deck-stated.yaml", "max_absolute_error",
     {"llem": ["1.41495", "0.37483", "0.09648", "0.02447", "0.00616"],
      "vhm": ["1.78076", "0.47926", "0.12437", "0.03168", "0.00800"]}),
]


def run(deck, tag, extra=()):
    out = os.path.join(OUT, tag)
    subprocess.run([H, "run", os.path.join("examples", deck), "--out", out, "--force", "-q", *extra], check=True)
    return json.load(open(os.path.join(out, "summary.json")))


def runs_of(summary, method):
    return [r for r in summary["runs"] if r["method"] == method]


def fmt(v):
    return "0" if v < 5e-13 else f"{v:.6g}"


for title, deck, stated_deck, stated_key, cols in TABLES:
    n_runs = len(next(iter(cols.values())))
    extra = ("study.values=[2, 4, 8]",) if "m-convergence" in deck else ()
    conv = run(deck, deck.replace("/", "_"), extra)
    stated = run(stated_deck, stated_deck.replace("/", "_"), extra) if stated_deck else conv
    print(f"\n### {title}\n")
    print("| method | n | m | delta | paper | Horizon, paper's convention | Horizon, stated definition |")
    print("|---|---|---|---|---|---|---|")
    for method, printed in cols.items():
        rc, rs = runs_of(conv, method), runs_of(stated, method)
        for k in range(n_runs):
            r = rc[k]
            print(f"| {method.upper()} | {r['n']} | {r['m']} | {r['horizon']:g} | {printed[k]} | {fmt(r['error'])} "
                  f"| {fmt(rs[k][stated_key])} |")
