#!/usr/bin/env bash
# Mechanics benchmark (make bench-mechanics): the glass-branching example for N steps at 1 and 2 threads, with and without
# fracture, double and (elastic only) float precision, with the exact box and discretization.fft_size=friendly (the box grown to 7-smooth node counts, same
# spacing), side by side in one run: seconds per step, seconds in the step's FFTs, FFT pairs per step, their ratio,
# memory per node (estimate and max RSS). FULL=1 adds the authors' 510 x 210 x 20 grid and its whole 660-step run.
# Usage: tools/bench_mechanics.sh HORIZON OUTDIR   -> OUTDIR/mechanics.md (a table for docs/benchmarks.md)
set -euo pipefail
H=$1; OUT=$2; STEPS=${STEPS:-30}
DECK="$(cd "$(dirname "$0")/.." && pwd)/examples/mechanics-glass-branching/deck.yaml"
mkdir -p "$OUT"
# The same plate without fracture (no G0): the elastic step.
sed 's/^material: .*/material: {model: bond_based, E: 72e9, rho: 2440, normalize: continuum}/' "$DECK" > "$OUT/elastic.yaml"
grids=("255,105,10")
[ "${FULL:-0}" = 1 ] && grids+=("510,210,20")
echo "| grid (FFT box) | fracture | precision | threads | s/step | s in FFTs/step | FFT pairs/step | step/FFT | bytes/node (est.) | max RSS |" > "$OUT/mechanics.md"
echo "|---|---|---|---|---|---|---|---|---|---|" >> "$OUT/mechanics.md"
for g in "${grids[@]}"; do
  for frac in yes no; do
    deck=$DECK; [ $frac = no ] && deck=$OUT/elastic.yaml
    precs=(double); [ $frac = no ] && precs+=(float)  # float is refused with fracture (docs/mechanics.md)
    for t in 1 2; do
     for fs in exact friendly; do
     for prec in "${precs[@]}"; do
      name=glass_${g//,/x}_${frac}_${prec}_t${t}_$fs
      /usr/bin/time -v -o "$OUT/$name.time" "$H" run "$deck" "discretization.cells=[$g]" "time.t_final=$(python3 -c "print($STEPS*5e-8)")" \
        output.fields=false discretization.fft_size=$fs precision=$prec --threads $t --out "$OUT/$name" --force -q
      /usr/bin/python3 - "$OUT/$name" "$g" $frac $t "$OUT/$name.time" $prec >> "$OUT/mechanics.md" <<'PY'
import json, re, sys
d, g, frac, t, tf, prec = sys.argv[1:7]
s = json.load(open(d + "/summary.json")); so = s["solver"]; n = so["accepted_steps"]
rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", open(tf).read()).group(1)) * 1024
nodes = 1
for c in s["cells"]: nodes *= c
print("| %s (%s) | %s | %s | %s | %.4f | %.4f | %.2f | %.3f | %.0f | %.0f MiB |" % (g.replace(",", " x "),
      " x ".join(str(c) for c in s["cells"]), frac, prec, t,
      so["step_seconds"] / n, so["fft_seconds_in_steps"] / n, so["fft_pairs_per_step"], so["step_over_fft"],
      s["memory_estimate_bytes"] / nodes, rss / 2**20))
PY
     done
     done
    done
  done
done
if [ "${FULL:-0}" = 1 ]; then
  /usr/bin/time -v -o "$OUT/glass_full.time" "$H" run "$DECK" "discretization.cells=[510,210,20]" --threads 2 --out "$OUT/glass_full" --force -q
  /usr/bin/python3 -c "import json; s=json.load(open('$OUT/glass_full/summary.json')); print('full 660-step run, 2 threads:', s['wall_seconds'], 's; branching at', s['branching_position'], 'speed', s.get('crack_speed_mean'))" >> "$OUT/mechanics.md"
  "$H" run "$DECK" "discretization.cells=[510,210,20]" discretization.fft_size=friendly --threads 2 --out "$OUT/glass_full_friendly" --force -q
  /usr/bin/python3 -c "import json; s=json.load(open('$OUT/glass_full_friendly/summary.json')); print('full 660-step run, fft_size friendly (512 x 210 x 20), 2 threads:', s['wall_seconds'], 's; branching at', s['branching_position'], 'speed', s.get('crack_speed_mean'))" >> "$OUT/mechanics.md"
fi
cat "$OUT/mechanics.md"
