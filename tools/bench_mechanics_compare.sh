#!/usr/bin/env bash
# Two horizon binaries side by side on the glass-branching example (docs/benchmarks.md, "Mechanics"): every
# configuration (fracture yes/no, 1 and 2 threads, exact and friendly FFT box) run by OLD then NEW, N steps each.
# Usage: tools/bench_mechanics_compare.sh OLD NEW [GRID (255,105,10)] [OUTDIR (out/bench/mechanics-compare)]
set -euo pipefail
OLD=$1; NEW=$2; G=${3:-255,105,10}; OUT=${4:-out/bench/mechanics-compare}/${G//,/x}; STEPS=${STEPS:-20}
DECK="$(cd "$(dirname "$0")/.." && pwd)/examples/mechanics-glass-branching/deck.yaml"
mkdir -p "$OUT"
sed 's/^material: .*/material: {model: bond_based, E: 72e9, rho: 2440, normalize: continuum}/' "$DECK" > "$OUT/elastic.yaml"
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
for frac in yes no; do
  deck=$DECK; [ $frac = no ] && deck=$OUT/elastic.yaml
  for t in 1 2; do for fs in exact friendly; do for b in old new; do
    H=$OLD; [ $b = new ] && H=$NEW
    name=${b}_${frac}_t${t}_$fs
    "$H" run "$deck" "discretization.cells=[$G]" "time.t_final=$(python3 -c "print($STEPS*5e-8)")" output.fields=false \
      discretization.fft_size=$fs --threads $t --out "$OUT/$name" --force -q
    python3 - "$OUT/$name" $b $frac $t $fs <<'PY'
import json, sys
d, b, frac, t, fs = sys.argv[1:]
s = json.load(open(d + "/summary.json")); so = s["solver"]; n = so["accepted_steps"]
print("%s fracture=%s threads=%s %-8s s/step %.4f fft/step %.4f non-fft %.4f step/FFT %.3f elastic %.12e" % (
    b, frac, t, fs, so["step_seconds"] / n, so["fft_seconds_in_steps"] / n,
    (so["step_seconds"] - so["fft_seconds_in_steps"]) / n, so["step_over_fft"], s["energy"]["elastic"]))
PY
  done; done; done
done
