#!/usr/bin/env bash
# MPI = serial for mechanics: a 3D deck with fictitious displacement/traction faces and fracture, and the 2D plate with a
# hole (static, GMRES), on 2 and 3 ranks; the 3D deck again with its displacement face on z- (pinned nodes on one slab); fields and the energy ledger match the serial run to 1e-12.
# $1 horizon, $2 scratch, $3 source dir, $4 h5_compare.
source "$(dirname "$0")/../support/cli_common.sh"
CMP="$4"
if ! "$H" list | grep -qE '^backends:.*\bmpi\b'; then echo "skipped: MPI not built"; exit 0; fi
MPIRUN=(mpirun --oversubscribe --allow-run-as-root --mca btl self,vader)
export OMP_NUM_THREADS=1 OMP_WAIT_POLICY=passive
cat > dyn.yaml <<'YAML'
problem: mechanics
horizon: 0.16
material: {model: state_based, E: 1.0, nu: 0.3, rho: 1.0, G0: 2e-5}
domain:
  omega: {lo: [0, 0, 0], hi: [1, 0.6, 0.5]}
  precracks: [{lo: [-1, 0.27, -1], hi: [0.4, 0.33, 2]}]
boundary:
  y-: {type: displacement, value: [0, "-0.004*t", 0]}
  y+: {type: traction, value: [0, 0.004, 0]}
  x+: {type: traction, value: [0, 0.002, 0], treatment: body_force}
discretization: {cells: [24, 20, 18], planner: estimate}
time: {t_final: 1.5}
output: {every: 5}
YAML
# Pinned nodes on the first slab only (a displacement face across the slab axis z, on a box whose nodes lie on it: 187
# pinned nodes, all on rank 0): every rank must take the same reductions (the Verlet stepper's fused energy sums are
# on only when no rank has a pinned node; a per-rank choice aborted with MPI_ERR_TRUNCATE).
sed -e 's/  y-: {type: displacement, value: \[0, "-0.004\*t", 0\]}/  z-: {type: displacement, value: [0, 0, "-0.004*t"]}/' \
  -e 's/t_final: 1.5}/t_final: 0.6}/' -e 's/cells: \[24, 20, 18\]/cells: [30, 24, 22]/' \
  -e 's/  omega: {lo: \[0, 0, 0\], hi: \[1, 0.6, 0.5\]}/&\n  box: {lo: [-0.36, -0.36, -0.36], hi: [1.44, 1.08, 0.96]}/' dyn.yaml > dynz.yaml
grep -q "z-: {type: displacement" dynz.yaml && grep -q "box: {lo" dynz.yaml && ok || bad "dynz.yaml: the edits did not apply"
PYTHON=python3
for deck in dyn.yaml dynz.yaml "$SRC/examples/mechanics-plate-hole-static/deck.yaml"; do
  name=$(basename "$deck" .yaml); [ "$name" = deck ] && name=hole
  # The static solve to 1e-14: the serial and distributed GMRES iterates differ by round-off, so agreement is the solve tolerance.
  ARGS=(); [ "$name" = hole ] && ARGS=("discretization.planner=estimate" "solver.tol=1e-14")
  expect 0 "" -- "$H" run "$deck" "${ARGS[@]}" --out $name-serial -q --threads 1
  for P in 2 3; do
    expect 0 "" -- "${MPIRUN[@]}" -np $P "$H" run "$deck" "${ARGS[@]}" --out $name-p$P -q --backend mpi
    out=$("$CMP" $name-p$P/fields.h5 $name-serial/fields.h5 1e-12 2>&1) && ok || bad "$name P=$P fields differ: $out"
    echo "$name P=$P: $out"
    "$PYTHON" - $name-p$P $name-serial <<'PY' && ok || bad "$name P=$P: summary differs"
import json, sys
a = json.load(open(sys.argv[1] + "/summary.json")); b = json.load(open(sys.argv[2] + "/summary.json"))
for k in ("kinetic", "elastic", "fracture", "external_work"):
    s = max(abs(b["energy"][k]), 1e-300)
    assert abs(a["energy"][k] - b["energy"][k]) <= 1e-12 * max(s, abs(b["energy"]["total"])), (k, a["energy"][k], b["energy"][k])
assert a["nodes"] == b["nodes"], (a["nodes"], b["nodes"])
if sys.argv[1].startswith("dynz"): assert b["nodes"]["pinned"] > 0, b["nodes"]
assert a["broken_nodes"] == b["broken_nodes"], (a["broken_nodes"], b["broken_nodes"])
if "max_relative_error" in b: assert abs(a["max_relative_error"] - b["max_relative_error"]) <= 1e-10 * b["max_relative_error"]
print(sys.argv[1], "broken", a["broken_nodes"], "fracture", a["energy"]["fracture"])
PY
  done
done
finish
