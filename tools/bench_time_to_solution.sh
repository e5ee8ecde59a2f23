#!/usr/bin/env bash
# Time to solution of the paper's 3D run (issue 17): the cube example at 128^3 from t = 0 to 1, each integrator and
# precision with 1 and 2 threads, FFT pairs and wall time against accuracy (max probe difference at t = 0.05, 0.1, 0.2,
# 0.5, 1 and |mean_u| at t = 1 against fixed-step RKL2 at dt 1e-3), forward Euler at the paper's dt (run to EULER_T,
# its wall time extrapolated in steps to t = 1). Writes OUTDIR/table.md and OUTDIR/work_precision.png.
# Usage: tools/bench_time_to_solution.sh [HORIZON] [OUTDIR]
#   env: CELLS (128), THREADS ("1 2"), EULER_T (0.2), BASE=binary (an older horizon run side by side: adaptive bdf2,
#        double), REF_RERUN=1 (redo the cached reference), QUICK=1 (2 threads only, no rkl2 rows), EXACT_REF=1 (also
#        an exact-in-time reference by the exponential integrator: a "vs exact" column and the reference's own error),
#        REPEAT=n (the per-thread rows n times, interleaved, each row keeping its fastest run: on a VM whose speed
#        drifts between runs the minimum is the run least disturbed), WAIT_POLICY (OMP_WAIT_POLICY of every run; unset:
#        libgomp's default, what `horizon run` gets from a shell, the best measured on 2 threads, docs/benchmarks.md)
# "wall s" is the run loop's summary.json wall_seconds; "process s" the whole `horizon run` (reading the deck, building
# the domain, maps and plans included).
# Rows: adaptive BDF2 (rtol 5e-4, atol 5e-6: its best setting), BDF2 with time.lift: box on the 0.05 landing grid
# (rtol 5e-3, atol 5e-5) and lifted with output.times at the five check times and steps up to 0.5 (bdf2-lift-times:
# rtol 1.2e-2, atol 1.2e-4, the best setting), double and float, and adaptive RKL2 (rtol 1e-3) per thread count; BDF2 at
# rtol 2e-4, 1e-3, 2e-3 and lifted BDF2 with output.times at 4e-3, 2e-2 (double, float) with the last thread count for the curves.
# BASE also runs the lifted float rows (0.05 grid and output.times) with the older binary (output.times also under
# OMP_WAIT_POLICY=passive, as earlier benches ran it). bdf2-lift-times-periodic: the best setting with
# solver.preconditioner: periodic (the zero-extended preconditioner, the best before 2026-12-25). quarter-*: the same run
# on the quarter-cube example (symmetry planes; rtol 8e-3 max norm, rms 2.5e-3; nowisdom: with HORIZON_FFTW_WISDOM=off).
# About 5 minutes at 128^3 on the 2-core machine (plus 1 for the reference on the first run).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
H=${1:-$ROOT/build/default/horizon}
OUT=${2:-$ROOT/out/bench/time-to-solution}
CELLS=${CELLS:-128}
THREADS=${THREADS:-1 2}
EULER_T=${EULER_T:-0.2}
[[ -n ${QUICK:-} ]] && THREADS=2
PY=/usr/bin/python3
D=$ROOT/examples/diffusion-3d-cube-cutout/deck.yaml
C=(discretization.cells="[$CELLS,$CELLS,$CELLS]" reference=null output.fields=false output.slices=false output.every=0
   output.checkpoint_every=0 time.t_final=1 -q --force)
BDF=(time.integrator=bdf2 time.dt=0.05 time.rtol=5e-4 time.atol=5e-6)
# time.lift: box (BDF2 on v = u - W, W the exact solution of the box without the cutout): its best setting.
LIFT=(time.integrator=bdf2 time.dt=0.05 time.rtol=5e-3 time.atol=5e-5 time.lift=box)
# The same with the steps free between the check times (output.times: steps land on them) and up to 0.5.
LIFT_TIMES=(time.integrator=bdf2 time.dt=0.5 time.rtol=1.2e-2 time.atol=1.2e-4 time.lift=box "output.times=[0.05,0.1,0.2,0.5,1]")
# The same with the root-mean-square error norm (time.error_norm: rms) at rtol 2.5e-3: fewer pairs at the same accuracy.
LIFT_RMS=(time.integrator=bdf2 time.dt=0.5 time.rtol=2.5e-3 time.atol=2.5e-5 time.error_norm=rms time.lift=box "output.times=[0.05,0.1,0.2,0.5,1]")
# The quarter cube (examples/diffusion-3d-cube-cutout-quarter: symmetry planes x = 0, y = 0; the full run's discrete
# solution on x, y >= 0 to round-off) on the same nodes, [5/8, 5/8, 1] x CELLS cells (CELLS a multiple of 32).
QD=$ROOT/examples/diffusion-3d-cube-cutout-quarter/deck.yaml
QC=(discretization.cells="[$((CELLS * 5 / 8)),$((CELLS * 5 / 8)),$CELLS]")
QUARTER=(time.integrator=bdf2 time.dt=0.5 time.rtol=8e-3 time.atol=8e-5 time.lift=box "output.times=[0.05,0.1,0.2,0.5,1]")
QUARTER_RMS=("${LIFT_RMS[@]}")
bdf_tol() { echo time.integrator=bdf2 time.dt=0.05 time.rtol="$1" time.atol="$($PY -c "print('%g' % ($1 / 100))")"; }
mkdir -p "$OUT"
{
  echo "binary: $H ($(stat -c %y "$H"))"
  [[ -n ${BASE:-} ]] && echo "base: $BASE ($(stat -c %y "$BASE"))"
  echo "host: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); start: $(date -u '+%F %T UTC'); $(uptime)"
  echo "cells: $CELLS; threads: $THREADS; euler to t = $EULER_T; OMP_WAIT_POLICY: ${WAIT_POLICY:-unset (libgomp default)}"
} > "$OUT/meta.txt"
cat "$OUT/meta.txt"
run() {  # NAME BINARY THREADS ARGS...
  local name=$1 bin=$2 th=$3; shift 3
  rm -rf "${OUT:?}/$name"
  local t0; t0=$(date +%s.%N)
  local deck=$D cells=()
  [[ $name == *quarter* ]] && deck=$QD cells=("${QC[@]}")
  env -u OMP_WAIT_POLICY ${WAIT_POLICY:+OMP_WAIT_POLICY=$WAIT_POLICY} "$bin" run "$deck" "${C[@]}" "${cells[@]}" --threads "$th" "$@" --out "$OUT/$name"
  $PY -c "import sys; print(round(float(sys.argv[2]) - float(sys.argv[1]), 3))" "$t0" "$(date +%s.%N)" > "$OUT/$name/process_seconds.txt"
  echo "$name: $($PY -c "import json,sys;s=json.load(open(sys.argv[1]));print(round(s['wall_seconds'],2),'s')" "$OUT/$name/summary.json")  (load $(cut -d' ' -f1 /proc/loadavg))" | tee -a "$OUT/meta.txt"
}
if [[ ! -f $OUT/ref/summary.json || -n ${REF_RERUN:-} ]]; then
  run ref "$H" 2 time.integrator=rkl2 time.dt=1e-3
fi
if [[ ! -f $OUT/ref-quarter/summary.json || -n ${REF_RERUN:-} ]]; then
  run ref-quarter "$H" 2 time.integrator=rkl2 time.dt=1e-3
fi
# EXACT_REF=1: the exponential integrator (exact in time to its CF error 1.2e-8 and solver.tol), about 140 s at 128^3.
if [[ -n ${EXACT_REF:-} && ( ! -f $OUT/exact/summary.json || -n ${REF_RERUN:-} ) ]]; then
  run exact "$H" 2 time.integrator=exponential time.dt=0.05 time.rational_degree=8 solver.tol=1e-9
fi
rm -rf "${OUT:?}"/run_*
run run_euler_double_t2 "$H" 2 time.integrator=euler time.dt=5.5e-5 time.t_final="$EULER_T"
REPEAT=${REPEAT:-1}
for rep in $(seq "$REPEAT"); do
  s=""; [[ $REPEAT -gt 1 ]] && s="@$rep"
  for th in $THREADS; do
    [[ -n ${BASE:-} ]] && run "run_base-bdf2_double_t$th$s" "$BASE" "$th" "${BDF[@]}"
    [[ -n ${BASE:-} ]] && run "run_base-bdf2-lift_float_t$th$s" "$BASE" "$th" "${LIFT[@]}" precision=float
    [[ -n ${BASE:-} ]] && run "run_base-bdf2-lift-times_float_t$th$s" "$BASE" "$th" "${LIFT_TIMES[@]}" precision=float
    # the best before 2026-12-25 as the earlier benches ran it: OMP_WAIT_POLICY=passive
    [[ -n ${BASE:-} ]] && WAIT_POLICY=passive run "run_base-bdf2-lift-times-passive_float_t$th$s" "$BASE" "$th" \
      "${LIFT_TIMES[@]}" precision=float
    run "run_bdf2_double_t$th$s" "$H" "$th" "${BDF[@]}"
    run "run_bdf2_float_t$th$s" "$H" "$th" "${BDF[@]}" precision=float
    run "run_bdf2-lift_double_t$th$s" "$H" "$th" "${LIFT[@]}"
    run "run_bdf2-lift_float_t$th$s" "$H" "$th" "${LIFT[@]}" precision=float
    run "run_bdf2-lift-times_double_t$th$s" "$H" "$th" "${LIFT_TIMES[@]}"
    run "run_bdf2-lift-times_float_t$th$s" "$H" "$th" "${LIFT_TIMES[@]}" precision=float
    run "run_bdf2-lift-times-periodic_float_t$th$s" "$H" "$th" "${LIFT_TIMES[@]}" precision=float solver.preconditioner=periodic
    run "run_bdf2-lift-times-rms_float_t$th$s" "$H" "$th" "${LIFT_RMS[@]}" precision=float
    run "run_quarter-lift-times_float_t$th$s" "$H" "$th" "${QUARTER[@]}" precision=float
    run "run_quarter-lift-times-rms_float_t$th$s" "$H" "$th" "${QUARTER_RMS[@]}" precision=float
    # a first run: no FFTW wisdom cached, the planner's measurements inside the process time
    HORIZON_FFTW_WISDOM=off run "run_quarter-lift-times-nowisdom_float_t$th$s" "$H" "$th" "${QUARTER[@]}" precision=float
    [[ -z ${QUICK:-} ]] && run "run_rkl2_double_t$th$s" "$H" "$th" time.integrator=rkl2 time.dt=0.05 time.rtol=1e-3 time.atol=1e-5
  done
done
if [[ $REPEAT -gt 1 ]]; then  # each row: a copy of its fastest repetition under the plain name
  for d in "$OUT"/run_*@1; do
    base=${d%@1}
    best=$($PY -c "import json,sys; print(min(sys.argv[1:], key=lambda d: json.load(open(d + '/summary.json'))['wall_seconds']))" "$base"@*)
    cp -r "$best" "$base"
  done
fi
# The work-precision curves: adaptive BDF2 at other tolerances, double and float, with the last thread count.
for r in 2e-4 1e-3 2e-3; do
  for p in double float; do
    # shellcheck disable=SC2046
    run "run_bdf2_${p}_t${th}_r$r" "$H" "$th" $(bdf_tol "$r") precision="$p"
  done
done
for r in 4e-3 2e-2; do
  for p in double float; do
    # shellcheck disable=SC2046
    run "run_bdf2-lift-times_${p}_t${th}_r$r" "$H" "$th" $(bdf_tol "$r") time.dt=0.5 "${LIFT_TIMES[@]:4}" precision="$p"
  done
done
$PY "$ROOT/tools/bench_time_to_solution_report.py" "$OUT"
