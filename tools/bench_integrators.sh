#!/usr/bin/env bash
# Time-to-accuracy benchmark of the FCBM time integrators (issue 6): forward Euler at the paper's dt against RKL2
# (fixed and adaptive), Crank-Nicolson, BDF2 (fixed and adaptive) on the 3D cube (64^3 default, to t = 1, nu = 10)
# and RKL2 against Euler on the 2D nonlinear example (N = 128, t = 5, against its exact solution).
# Usage: tools/bench_integrators.sh [OUTDIR]
#   env: HORIZON=binary  CELLS=64  REPEATS=1  QUICK=1 (fewer runs)  REF=euler|rkl2|bdf2  EULER_T=t  SKIP_2D=1
# The accuracy measure (tools/bench_integrators_report.py): max over the 5 probes of |u - u_ref| at
# t = 0.05, 0.1, 0.2, 0.5 (linear interpolation in the every-step probe history; the adaptive and implicit runs
# land on these times), plus the t = 1 probes, mid-plane slices and mean_u for information.
# Reference (REF): euler = Richardson-extrapolated forward Euler (4 u(dt/4) - u(dt)) / 3, dt = 5.5e-5 (default up
# to 64^3); above 64^3, where the dt/4 Euler run would take an hour: rkl2 = adaptive RKL2 at rtol 1e-6, atol 1e-8
# (default when the binary accepts adaptive rkl2), else bdf2 = adaptive BDF2 at rtol 1e-6, atol 1e-8, solver.tol
# 1e-10. At 64^3 they are within 3.6e-6 and 4.4e-6 of the Richardson reference (docs/benchmarks.md). The reference
# run is kept and reused when OUTDIR/ref_*/summary.json exists (REF_RERUN=1 to redo it).
# EULER_T (default 1; 0.2 above 64^3): forward Euler runs to this time only; the report extrapolates its wall time
# linearly in steps to t = 1 (the cost per step is constant) and says so. Its error is then measured at the times
# <= EULER_T (at 64^3 its error at t = 0.5 is 2.5e-8, four orders below the maximum at t = 0.05).
# All runs: --threads 1, no field output. Methods are interleaved per repeat so that load affects them alike.
# Needs /usr/bin/python3 with numpy + matplotlib (Debian's), not a pyenv python.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
OUT=${1:-$ROOT/out/bench/integrators}
CELLS=${CELLS:-64}
REPEATS=${REPEATS:-1}
if [[ -z "${EULER_T:-}" ]]; then EULER_T=1; ((CELLS > 64)) && EULER_T=0.2; fi
PY=/usr/bin/python3
if [[ -z "${HORIZON:-}" ]]; then
  HORIZON=$ROOT/build/dev/horizon
  [[ $ROOT/build/default/horizon -nt $HORIZON ]] && HORIZON=$ROOT/build/default/horizon
fi
mkdir -p "$OUT"
rm -rf "${OUT:?}"/3d_* "${OUT:?}"/2d_*  # runs of an earlier invocation (the reference ref_* is kept)
D3=$ROOT/examples/diffusion-3d-cube-cutout/deck.yaml
D2=$ROOT/examples/diffusion-2d-nonlinear/deck.yaml
C3=(discretization.cells="[$CELLS,$CELLS,$CELLS]" reference=null output.fields=false output.slices=true output.every=0
    output.checkpoint_every=0 time.t_final=1 -q --threads 1 --force)
C2=(discretization.cells="[128,128]" output.fields=false output.slices=false output.every=0 time.t_final=5
    -q --threads 1 --force)
# Adaptive RKL2 needs time.rtol/atol with time.integrator: rkl2 in the deck parser (see docs/benchmarks.md).
RKL2_ADAPTIVE=1
"$HORIZON" check "$D3" reference=null time.integrator=rkl2 time.dt=0.05 time.rtol=1e-3 >/dev/null 2>&1 || RKL2_ADAPTIVE=
if [[ -z "${REF:-}" ]]; then
  REF=euler
  if ((CELLS > 64)); then REF=bdf2; [[ -n $RKL2_ADAPTIVE ]] && REF=rkl2; fi
fi
{
  echo "binary: $HORIZON ($(stat -c %y "$HORIZON"))"
  grep -h '^CMAKE_BUILD_TYPE' "$(dirname "$HORIZON")/CMakeCache.txt" 2>/dev/null || true
  echo "host: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); start: $(uptime)"
  echo "cells: $CELLS; reference: $REF; euler to t = $EULER_T; repeats: $REPEATS"
  [[ -n $RKL2_ADAPTIVE ]] || echo "adaptive rkl2: not accepted by this binary's deck parser (time.rtol with rkl2), skipped"
} | tee "$OUT/meta.txt"

# Each run NAME DECK overrides... is registered; run_all runs the list REPEATS times, interleaved, and keeps the
# repeat with the smallest wall time (summary wall_seconds = the time loop).
NAMES=(); declare -A ARGS
add() { local name=$1; shift; NAMES+=("$name"); ARGS[$name]=$(printf '%q ' "$@"); }
run_all() {
  declare -A best
  for ((r = 0; r < REPEATS; ++r)); do
    for name in "${NAMES[@]}"; do
      eval "set -- ${ARGS[$name]}"
      "$HORIZON" run "$@" --out "$OUT/$name.r$r"
      local w; w=$($PY -c "import json,sys;print(json.load(open(sys.argv[1]))['wall_seconds'])" "$OUT/$name.r$r/summary.json")
      if [[ -z ${best[$name]:-} ]] || $PY -c "import sys;sys.exit(0 if float(sys.argv[1])<float(sys.argv[2]) else 1)" "$w" "${best[$name]}"; then
        best[$name]=$w; rm -rf "${OUT:?}/$name"; mv "$OUT/$name.r$r" "$OUT/$name"
      else
        rm -rf "${OUT:?}/$name.r$r"
      fi
      echo "$name (repeat $r): wall $w s  (load: $(cut -d' ' -f1-3 /proc/loadavg))" | tee -a "$OUT/meta.txt"
    done
  done
}

# --- 3D reference (untimed) ---
if [[ $REF == euler ]]; then
  if [[ ! -f $OUT/ref_euler_dt4/summary.json || -n ${REF_RERUN:-} ]]; then
    "$HORIZON" run "$D3" "${C3[@]}" time.integrator=euler time.dt=1.375e-5 --out "$OUT/ref_euler_dt4"
  fi
elif [[ $REF == rkl2 ]]; then
  [[ -n $RKL2_ADAPTIVE ]] || { echo "REF=rkl2 needs adaptive rkl2 in the binary (use REF=bdf2)" >&2; exit 1; }
  if [[ ! -f $OUT/ref_rkl2/summary.json || -n ${REF_RERUN:-} ]]; then
    "$HORIZON" run "$D3" "${C3[@]}" time.integrator=rkl2 time.dt=0.05 time.rtol=1e-6 time.atol=1e-8 --out "$OUT/ref_rkl2"
  fi
else
  if [[ ! -f $OUT/ref_bdf2/summary.json || -n ${REF_RERUN:-} ]]; then
    "$HORIZON" run "$D3" "${C3[@]}" time.integrator=bdf2 time.dt=0.05 time.rtol=1e-6 time.atol=1e-8 solver.tol=1e-10 \
      --out "$OUT/ref_bdf2"
  fi
fi
# --- 3D runs ---
add 3d_euler_5.5e-5 "$D3" "${C3[@]}" time.integrator=euler time.dt=5.5e-5 time.t_final="$EULER_T"
if [[ -n $RKL2_ADAPTIVE ]]; then
  for rt in 1e-3 3e-4; do
    add 3d_rkl2a_rtol$rt "$D3" "${C3[@]}" time.integrator=rkl2 time.dt=0.05 time.rtol=$rt time.atol=$($PY -c "print($rt*1e-2)")
  done
fi
for rt in 5e-4 3e-4 1e-4; do
  add 3d_bdf2a_rtol$rt "$D3" "${C3[@]}" time.integrator=bdf2 time.dt=0.05 time.rtol=$rt time.atol=$($PY -c "print($rt*1e-2)")
done
if [[ -z ${QUICK:-} ]]; then
  [[ -n $RKL2_ADAPTIVE ]] && add 3d_rkl2a_rtol2e-3 "$D3" "${C3[@]}" time.integrator=rkl2 time.dt=0.05 time.rtol=2e-3 time.atol=2e-5
  add 3d_bdf2a_rtol1e-3 "$D3" "${C3[@]}" time.integrator=bdf2 time.dt=0.05 time.rtol=1e-3 time.atol=1e-5
  for dt in 5e-3 2e-3 1e-3; do add 3d_rkl2_$dt "$D3" "${C3[@]}" time.integrator=rkl2 time.dt=$dt; done
  for dt in 1e-2 5e-3; do add 3d_cn_$dt "$D3" "${C3[@]}" time.integrator=cn time.dt=$dt; done
  for dt in 1e-2 5e-3 2e-3; do add 3d_bdf2_$dt "$D3" "${C3[@]}" time.integrator=bdf2 time.dt=$dt; done
fi
# --- 2D nonlinear runs (exact solution) ---
if [[ -z ${SKIP_2D:-} ]]; then
  add 2d_euler_1e-2 "$D2" "${C2[@]}" time.integrator=euler time.dt=1e-2
  add 2d_euler_1e-1 "$D2" "${C2[@]}" time.integrator=euler time.dt=1e-1
  for dt in 1e-1 2.5e-1 5e-1 1; do add 2d_rkl2_$dt "$D2" "${C2[@]}" time.integrator=rkl2 time.dt=$dt; done
fi
run_all
echo "end: $(uptime)" | tee -a "$OUT/meta.txt"
$PY "$ROOT/tools/bench_integrators_report.py" "$OUT"
