#!/usr/bin/env bash
# FCBM steady solve vs the bar's EDM on the same nodes (examples/diffusion-1d-steady-bar), n = 32, 64, 128 at m = 2.
# Usage: tools/steady_bar_compare.sh [OUTDIR]   env HORIZON=binary (default build/dev/horizon)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
H=${HORIZON:-$ROOT/build/dev/horizon}
OUT=${1:-$ROOT/out/diffusion-1d-steady-bar}
EX=$ROOT/examples/diffusion-1d-steady-bar
mkdir -p "$OUT"
echo "| n | h | max\|u_FCBM − u_EDM\| one-point (deck.yaml) | max\|u_FCBM − u_EDM\| trapezoid (deck-trapezoid.yaml) | max\|u_EDM\| |"
echo "|---|---|---|---|---|"
for n in 32 64 128; do
  c=$((n * 3 / 2)); d=$(/usr/bin/python3 -c "print(2/$n)")
  "$H" run "$EX/bar.yaml" -q --force bar.n=$n --out "$OUT/bar-$n" >/dev/null
  for k in deck deck-trapezoid; do
    "$H" run "$EX/$k.yaml" -q --force --threads 1 discretization.cells="[$c]" horizon=$d --out "$OUT/$k-$n" >/dev/null
  done
  /usr/bin/python3 - "$OUT" $n <<'PY'
import sys, numpy as np
out, n = sys.argv[1], sys.argv[2]
b = np.loadtxt(f"{out}/bar-{n}/solution.csv", delimiter=",", skiprows=1)
def diff(k):
    f = np.loadtxt(f"{out}/{k}-{n}/field_000001.csv", delimiter=",", skiprows=1)
    return max(abs(f[np.argmin(abs(f[:, 0] - x)), 1] - u) for x, u in b[:, 1:])
print(f"| {n} | 1/{n} | {diff('deck'):.3e} | {diff('deck-trapezoid'):.1e} | {abs(b[:, 2]).max():.3g} |")
PY
done
