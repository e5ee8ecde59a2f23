#!/usr/bin/env bash
# Strong scaling of the 3D step (examples/diffusion-3d-cube-cutout at N^3): serial cpu backend vs the MPI backend at P ranks.
# Usage: tools/bench_mpi_scaling.sh [BUILD_DIR=build/mpi] [N=128] [REPEATS=3] [RANKS="1 2"] > report.json
# Prints one JSON object: per configuration the min / all seconds_per_step of the repeats and the step-cost parts.
set -euo pipefail
BUILD=${1:-build/mpi}; N=${2:-128}; REPEATS=${3:-3}; RANKS=${4:-"1 2"}
H="$BUILD/horizon"; DECK=examples/diffusion-3d-cube-cutout/deck.yaml
OUT=$(mktemp -d); trap 'rm -rf "$OUT"' EXIT
# 20 steps of fixed dt (below the Euler limit at 128^3), no field output, FFTW_ESTIMATE plans (MEASURE planning at
# 128^3 takes longer than the run; the same flag for every configuration).
ARGS=("discretization.cells=[$N,$N,$N]" "time.dt=5e-6" "time.t_final=1e-4" "output.fields=false"
      "discretization.planner=estimate" "probes=[]")
export OMP_WAIT_POLICY=passive
MPIRUN=(mpirun --oversubscribe --allow-run-as-root --mca btl self,vader --bind-to none)
run() {  # name, command...
  local name=$1; shift
  for r in $(seq "$REPEATS"); do
    "$@" --out "$OUT/$name-$r" --force -q >/dev/null 2>"$OUT/$name-$r.err" || { cat "$OUT/$name-$r.err" >&2; exit 1; }
  done
  python3 - "$OUT" "$name" "$REPEATS" <<'PY'
import json, sys
d, name, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
runs = [json.load(open(f"{d}/{name}-{r}/summary.json")) for r in range(1, n + 1)]
sps = [1.0 / s["steps_per_second"] for s in runs]
best = runs[sps.index(min(sps))]
row = {"seconds_per_step_min": min(sps), "seconds_per_step_all": sps, "steps": best["steps"],
       "threads_per_rank": best["threads"], "ranks": best.get("ranks", 1), "backend": best.get("backend", "cpu")}
if "step_cost" in best: row["step_cost_of_best"] = best["step_cost"]
print(json.dumps({name: row}))
PY
}
{
  echo "{\"load_average_before\": \"$(cut -d' ' -f1-3 /proc/loadavg)\", \"cores\": $(nproc), \"N\": $N, \"repeats\": $REPEATS}"
  run serial-t1 "$H" run "$DECK" "${ARGS[@]}" --threads 1 --backend cpu
  run serial-t2 "$H" run "$DECK" "${ARGS[@]}" --threads 2 --backend cpu
  for P in $RANKS; do
    run mpi-p$P "${MPIRUN[@]}" -np "$P" -x OMP_WAIT_POLICY "$H" run "$DECK" "${ARGS[@]}" --threads 1 --backend mpi
  done
  echo "{\"load_average_after\": \"$(cut -d' ' -f1-3 /proc/loadavg)\"}"
} | python3 -c "import json,sys; r={}; [r.update(json.loads(l)) for l in sys.stdin if l.strip()]; print(json.dumps(r, indent=2))"
