#!/usr/bin/env bash
# Time-to-accuracy benchmark of the FCBM time integrators (issue 6): forward Euler at the paper's dt against RKL2,
# Crank-Nicolson, BDF2 (fixed and adaptive) on the 3D cube (64^3 default, to t = 1, nu = 10) and RKL2 against Euler
# on the 2D nonlinear example (N = 128, t = 5, against its exact solution).
# Usage: tools/bench_integrators.sh [OUTDIR]   env: HORIZON=binary  CELLS=64  REPEATS=1  QUICK=1 (fewer runs)
# The 3D reference is Richardson-extrapolated forward Euler: (4 u(dt/4) - u(dt)) / 3 with dt = 5.5e-5 (probes at
# t = 0.05, 0.1, 0.2, 0.5 interpolated linearly in time from the every-step probe history, and the final state).
# The dt/4 run is kept and reused when OUTDIR/ref_euler_dt4/summary.json exists (REF_RERUN=1 to redo it).
# Needs /usr/bin/python3 with numpy + matplotlib (Debian's), not a pyenv python.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
OUT=${1:-$ROOT/out/bench/integrators}
CELLS=${CELLS:-64}
REPEATS=${REPEATS:-1}
PY=/usr/bin/python3
if [[ -z "${HORIZON:-}" ]]; then
  HORIZON=$ROOT/build/dev/horizon
  [[ $ROOT/build/default/horizon -nt $HORIZON ]] && HORIZON=$ROOT/build/default/horizon
fi
mkdir -p "$OUT"
D3=$ROOT/examples/diffusion-3d-cube-cutout/deck.yaml
D2=$ROOT/examples/diffusion-2d-nonlinear/deck.yaml
C3=(discretization.cells="[$CELLS,$CELLS,$CELLS]" reference=null output.fields=false output.slices=true output.every=0
    output.checkpoint_every=0 time.t_final=1 -q --threads 1 --force)
C2=(discretization.cells="[128,128]" output.fields=false output.slices=false output.every=0 time.t_final=5
    -q --threads 1 --force)
{
  echo "binary: $HORIZON ($(stat -c %y "$HORIZON"))"
  grep -h '^CMAKE_BUILD_TYPE' "$(dirname "$HORIZON")/CMakeCache.txt" 2>/dev/null || true
  echo "host: $(nproc) cores; start: $(uptime)"
} | tee "$OUT/meta.txt"

run() {  # run NAME DECK overrides... ; min wall over REPEATS (summary wall_seconds = the time loop)
  local name=$1; shift; local deck=$1; shift
  local best=""
  for ((r = 0; r < REPEATS; ++r)); do
    "$HORIZON" run "$deck" "$@" --out "$OUT/$name.r$r"
    local w; w=$($PY -c "import json,sys;print(json.load(open(sys.argv[1]))['wall_seconds'])" "$OUT/$name.r$r/summary.json")
    if [[ -z $best ]] || $PY -c "import sys;sys.exit(0 if float(sys.argv[1])<float(sys.argv[2]) else 1)" "$w" "$best"; then
      best=$w; rm -rf "$OUT/$name"; cp -r "$OUT/$name.r$r" "$OUT/$name"
    fi
    rm -rf "$OUT/$name.r$r"
  done
  echo "$name: wall ${best} s  (load: $(cut -d' ' -f1-3 /proc/loadavg))" | tee -a "$OUT/meta.txt"
}

# --- 3D reference (Euler at dt/4, untimed) ---
if [[ ! -f $OUT/ref_euler_dt4/summary.json || -n ${REF_RERUN:-} ]]; then
  "$HORIZON" run "$D3" "${C3[@]}" time.integrator=euler time.dt=1.375e-5 --out "$OUT/ref_euler_dt4"
fi
# --- 3D runs ---
run 3d_euler_5.5e-5 "$D3" "${C3[@]}" time.integrator=euler time.dt=5.5e-5
for dt in 5e-3 2e-3 1e-3; do run 3d_rkl2_$dt "$D3" "${C3[@]}" time.integrator=rkl2 time.dt=$dt; done
for dt in 1e-2 5e-3; do run 3d_cn_$dt "$D3" "${C3[@]}" time.integrator=cn time.dt=$dt; done
for dt in 1e-2 5e-3 2e-3; do run 3d_bdf2_$dt "$D3" "${C3[@]}" time.integrator=bdf2 time.dt=$dt; done
[[ -z ${QUICK:-} ]] && run 3d_bdf2_5e-3_tol1e-6 "$D3" "${C3[@]}" time.integrator=bdf2 time.dt=5e-3 solver.tol=1e-6
for rt in 1e-3 1e-4; do
  run 3d_bdf2a_rtol$rt "$D3" "${C3[@]}" time.integrator=bdf2 time.dt=0.05 time.rtol=$rt time.atol=$($PY -c "print($rt*1e-2)")
done
# --- 2D nonlinear runs (exact solution) ---
run 2d_euler_1e-2 "$D2" "${C2[@]}" time.integrator=euler time.dt=1e-2
run 2d_euler_1e-1 "$D2" "${C2[@]}" time.integrator=euler time.dt=1e-1
for dt in 1e-1 2.5e-1 5e-1 1; do run 2d_rkl2_$dt "$D2" "${C2[@]}" time.integrator=rkl2 time.dt=$dt; done
echo "end: $(uptime)" | tee -a "$OUT/meta.txt"
$PY "$ROOT/tools/bench_integrators_report.py" "$OUT"
