#!/usr/bin/env bash
# MPI backend tests: P = 1..4 ranks give the serial fields to <= 1e-12 relative; restart across rank counts matches.
# $1 horizon, $2 scratch, $3 source dir, $4 h5_compare, $5 case (3d | 3d-rk4 | 3d-quarter | 2d | 2d-faces |
# 2d-faces-vp | 2d-faces-exponential | restart).
source "$(dirname "$0")/../support/cli_common.sh"
CMP="$4"; CASE="$5"
if ! "$H" list | grep -qE '^backends:.*\bmpi\b'; then echo "skipped: MPI not built"; exit 0; fi
MPIRUN=(mpirun --oversubscribe --allow-run-as-root --mca btl self,vader)
export OMP_NUM_THREADS=1 OMP_WAIT_POLICY=passive
TOL=1e-12
case "$CASE" in
  3d|3d-rk4|restart)
    # The example without its serial-only extras (the FD reference and the slice CSVs; the MPI engine skips them).
    DECK="$SCRATCH/deck-3d.yaml"
    grep -vE '^reference:|^  slices:' "$SRC/examples/diffusion-3d-cube-cutout/deck.yaml" > "$DECK"
    # 26 planes along z: at P = 4 (slabs of 7) the cutout's mirror maps read values of the neighbouring slab.
    ARGS=("discretization.cells=[24,24,26]" "time.t_final=0.003" "output.every=7" "discretization.planner=estimate")
    [ "$CASE" = 3d-rk4 ] && ARGS+=("time.integrator=rk4") ;;
  3d-quarter)
    # Symmetry planes x = 0, y = 0 crossed by the penny: its Gamma nodes beyond them take two mirrors.
    DECK="$SRC/examples/diffusion-3d-cube-cutout-quarter/deck.yaml"
    ARGS=("time.t_final=0.003" "output.every=7" "discretization.planner=estimate") ;;
  2d)
    DECK="$SRC/examples/diffusion-2d-nonlinear/deck.yaml"
    ARGS=("discretization.cells=[32,32]" "time.t_final=0.05" "output.every=2" "discretization.planner=estimate") ;;
  2d-faces|2d-faces-vp|2d-faces-exponential)
    DECK="$SRC/tests/mpi/decks/diffusion-2d-faces.yaml"
    ARGS=()
    [ "$CASE" = 2d-faces-vp ] && ARGS+=("constraint.method=vp" "constraint.penalty=0.01" "time.dt=0.002")
    # The exponential integrator needs data constant in t; its complex solves go through the slab transforms.
    [ "$CASE" = 2d-faces-exponential ] && ARGS+=("time.integrator=exponential" "time.dt=0.02" "output.every=1"
                                               "boundary.y-.value=sin(pi*x)" "source=x*y" "solver.tol=1e-13") ;;
  *) echo "unknown case $CASE"; exit 2 ;;
esac
summary() { "$PYTHON" -c "import json,sys; s=json.load(open('$1/summary.json')); print(s$2)"; }
PYTHON=python3

if [ "$CASE" != restart ]; then
  expect 0 "" -- "$H" run "$DECK" "${ARGS[@]}" --out serial -q --threads 1
  for P in 1 2 3 4; do
    expect 0 "" -- "${MPIRUN[@]}" -np $P "$H" run "$DECK" "${ARGS[@]}" --out p$P -q --backend mpi
    [ -f p$P/fields.xmf ] && ok || bad "P=$P: no fields.xmf"
    out=$("$CMP" p$P/fields.h5 serial/fields.h5 $TOL 2>&1) && ok || bad "P=$P fields differ from serial: $out"
    echo "P=$P: $out"
    [ "$(summary p$P "['ranks']")" = $P ] && ok || bad "P=$P: summary ranks"
    [ "$(summary p$P "['steps']")" = "$(summary serial "['steps']")" ] && ok || bad "P=$P: step count"
    "$PYTHON" - p$P serial <<'PY' && ok || bad "P=$P: summary values differ"
import json, sys
a = json.load(open(sys.argv[1] + "/summary.json")); b = json.load(open(sys.argv[2] + "/summary.json"))
scale = max(abs(p["u"]) for p in b["probes"]) or 1
assert all(abs(p["u"] - q["u"]) <= 1e-12 * scale for p, q in zip(a["probes"], b["probes"])), (a["probes"], b["probes"])
assert abs(a["mean_u"] - b["mean_u"]) <= 1e-12 * max(abs(b["mean_u"]), 1e-300)
assert a["nodes"] == b["nodes"], (a["nodes"], b["nodes"])
for k in ("max_relative_error", "final_relative_error"):
    if k in b: assert abs(a[k] - b[k]) <= 1e-12 * max(b[k], 1e-300) + 1e-15, (k, a[k], b[k])
PY
    cmp -s <(tail -n +2 p$P/probes.csv | cut -d, -f1) <(tail -n +2 serial/probes.csv | cut -d, -f1) && ok || bad "P=$P: probes.csv steps"
  done
  if [ "$CASE" = 2d-faces ] || [ "$CASE" = 2d-faces-exponential ]; then  # the halo exchange is exercised at P = 4
    v=$(summary p4 "['step_cost']['halo_values_per_exchange']")
    [ "$v" -gt 0 ] && ok || bad "P=4: no halo values exchanged ($v)"
  fi
  if [ "$CASE" = 3d ]; then
    v=$(summary p4 "['step_cost']['halo_values_per_exchange']")  # slabs of 7 planes: cutout mirrors cross ranks
    [ "$v" -gt 0 ] && ok || bad "P=4: no halo values exchanged ($v)"
    [ -f p2/.horizon.lock ] && bad "lock left behind" || ok
  fi
else
  # Reference: uninterrupted serial run with checkpoints; then write with 2 ranks and restart with 1, 3 and serially.
  C=("output.checkpoint_every=8" "output.keep_checkpoints=0")  # all kept: the restarts below read step 8
  expect 0 "" -- "$H" run "$DECK" "${ARGS[@]}" "${C[@]}" --out ref -q --threads 1
  last=$(summary ref "['checkpoint']")
  expect 0 "" -- "${MPIRUN[@]}" -np 2 "$H" run "$DECK" "${ARGS[@]}" "${C[@]}" --out w2 -q --backend mpi
  out=$("$CMP" w2/checkpoint_000008.h5 ref/checkpoint_000008.h5 $TOL arrays/ 2>&1) && ok || bad "P=2 checkpoint differs: $out"
  for P in 1 3; do
    expect 0 "" -- "${MPIRUN[@]}" -np $P "$H" run "$DECK" "${ARGS[@]}" "${C[@]}" --out r$P -q --backend mpi \
      --restart w2/checkpoint_000008.h5
    [ "$(summary r$P "['restarted_from_step']")" = 8 ] && ok || bad "P=$P: did not restart from step 8"
    out=$("$CMP" r$P/$last ref/$last $TOL arrays/ 2>&1) && ok || bad "restart 2 -> $P ranks: final state differs: $out"
    echo "restart 2 -> $P: $out"
  done
  expect 0 "" -- "$H" run "$DECK" "${ARGS[@]}" "${C[@]}" --out rs -q --threads 1 --restart w2/checkpoint_000008.h5
  out=$("$CMP" rs/$last ref/$last $TOL arrays/ 2>&1) && ok || bad "restart 2 ranks -> serial: final state differs: $out"
  echo "restart 2 -> serial: $out"
  expect 0 "" -- "${MPIRUN[@]}" -np 3 "$H" run "$DECK" "${ARGS[@]}" "${C[@]}" --out r3s -q --backend mpi \
    --restart ref/checkpoint_000008.h5
  out=$("$CMP" r3s/$last ref/$last $TOL arrays/ 2>&1) && ok || bad "restart serial -> 3 ranks: final state differs: $out"
  # A changed deck is refused on every rank (an input error, exit 2, no hang).
  expect 2 "different deck" -- "${MPIRUN[@]}" -np 2 "$H" run "$DECK" "${ARGS[@]}" "${C[@]}" diffusivity=11 --out bad -q \
    --backend mpi --restart w2/checkpoint_000008.h5
  # Blow-up on 2 ranks (dt 10 x the stable limit, forced): exit 1, status failed with the step and the dt advice,
  # the last good checkpoint named and readable (a restart from it runs again).
  lim=$(summary ref "['dt_limit']")
  dt10=$("$PYTHON" -c "print(10 * $lim)")
  tf=$("$PYTHON" -c "print(80 * 10 * $lim)")
  expect 1 "blew up" -- "${MPIRUN[@]}" -np 2 "$H" run "$DECK" "${ARGS[@]}" time.dt=$dt10 time.force_dt=true time.t_final=$tf \
    output.every=4 output.checkpoint_every=4 --out blow -q --backend mpi
  [ "$(summary blow "['status']")" = failed ] && ok || bad "blow-up: status is not failed"
  summary blow "['reason']" | grep -q "use time.dt <=" && ok || bad "blow-up: no dt advice in the reason"
  good=$(summary blow "['last_good_checkpoint']")
  [ -f "blow/$good" ] && ok || bad "blow-up: the last good checkpoint $good is missing"
  expect 1 "blew up" -- "${MPIRUN[@]}" -np 2 "$H" run "$DECK" "${ARGS[@]}" time.dt=$dt10 time.force_dt=true time.t_final=$tf \
    output.every=4 output.checkpoint_every=4 --out blow2 -q --backend mpi --restart "blow/$good"
  # Several ranks with backend cpu: an input error, never every rank running the whole problem.
  expect 2 "runs on one process" -- "${MPIRUN[@]}" -np 2 "$H" run "$DECK" "${ARGS[@]}" --out cpu2 -q --backend cpu
fi
finish
