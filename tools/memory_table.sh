#!/usr/bin/env bash
# Preflight memory estimate vs measured peak RSS (/usr/bin/time -v) for the main stepper kinds, as a markdown table
# (docs/reliability.md). Usage: tools/memory_table.sh [HORIZON] [OUTDIR] [SIZES...]   (default sizes: 64 128)
set -euo pipefail
H=${1:-build/default/horizon}
OUT=${2:-out/memory-table}
shift $(( $# >= 2 ? 2 : $# ))
SIZES=("$@")
[ ${#SIZES[@]} -eq 0 ] && SIZES=(64 128)
ROOT=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$OUT"
cube() {  # the cube deck of tests/unit/test_preflight.cpp with a boundary block
  cat <<DECK
problem: diffusion
diffusivity: 1
horizon: 0.1
kernel: {type: conic, c: 1}
domain:
  omega: {lo: [-1, -1, -1], hi: [1, 1, 1]}
boundary: $1
discretization: {cells: [N, N, N], planner: estimate}
time: {t_final: 1.0e-4, dt: 2.0e-5}
initial: exp(-x^2-y^2-z^2)
output: {every: 2}
DECK
}
FACES='{x-: {type: dirichlet, value: 0}, x+: {type: dirichlet, value: 0}, y-: {type: neumann, value: 0}, y+: {type: neumann, value: 0}, z-: {type: dirichlet, value: 0}, z+: {type: dirichlet, value: 0}}'
cube '{volume: 0}' >"$OUT/volume.yaml"
cube "$FACES" >"$OUT/faces.yaml"
CUT=$ROOT/examples/diffusion-3d-cube-cutout/deck.yaml
cases=(
  "euler (fused), volume|$OUT/volume.yaml|"
  "euler, faces|$OUT/faces.yaml|"
  "euler, faces + source + exact + checkpoints|$OUT/faces.yaml|source=sin(x) exact=exp(-x^2-y^2-z^2) output.checkpoint_every=2"
  "rk4 + vp (fused)|$OUT/volume.yaml|time.integrator=rk4 constraint.method=vp constraint.penalty=0.5"
  "precision float (fused euler)|$OUT/volume.yaml|precision=float"
  "nonlinear f = h = 1 + u^2 (FFT operator, euler)|$OUT/volume.yaml|nonlinear.f=1+u^2 nonlinear.h=1+u^2"
  "rkl2|$OUT/faces.yaml|time.integrator=rkl2"
  "cn, faces|$OUT/faces.yaml|time.integrator=cn"
  "bdf2, faces|$OUT/faces.yaml|time.integrator=bdf2"
  "cutout example (euler, fd reference, slices)|$CUT|time.t_final=2.2e-4 time.dt=5.5e-5 output.every=2"
)
echo "| case | $(for n in "${SIZES[@]}"; do printf '%s^3 estimate / RSS (MiB) | ratio | ' "$n"; done)"
echo "|---|$(for n in "${SIZES[@]}"; do printf -- '---|---|'; done)"
for c in "${cases[@]}"; do
  IFS='|' read -r name deck ov <<<"$c"
  row="| $name |"
  for n in "${SIZES[@]}"; do
    d="$OUT/run-$n"
    # shellcheck disable=SC2086
    /usr/bin/time -v -o "$d.time" "$H" run "$deck" "discretization.cells=[$n,$n,$n]" $ov threads=1 --out "$d" --force -q \
      >/dev/null 2>"$d.err" || { row+=" failed: $(tail -1 "$d.err") | |"; continue; }
    rss=$(awk -F: '/Maximum resident/ {print $2 / 1024}' "$d.time")
    est=$(/usr/bin/python3 -c "import json; print(json.load(open('$d/summary.json'))['memory_estimate_bytes'] / 2**20)")
    row+=$(/usr/bin/python3 -c "print(' %.1f / %.1f | %.2f |' % ($est, $rss, $est / $rss))")
  done
  echo "$row"
done
