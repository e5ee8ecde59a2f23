#!/usr/bin/env bash
# GPU device check: builds the cuda preset, runs the gpu tests (GPU = CPU to 1e-12) and times the 3D step cpu vs cuda into a JSON report.
# Usage (repo root, on a machine with an NVIDIA GPU): bash tools/device-check.sh   -> $OUT/ (or out/device-check/)
# DEVICE_CHECK_SIZES="128 256 512" (default) picks the timed N; DEVICE_CHECK_BUDGET_S (450) the time budget.
# Every stage has a timeout; report.json is (re)written after each stage, so a failed or killed run leaves a partial report.
set -euo pipefail
cd "$(dirname "$0")/.."
OUTDIR=${OUT:-out/device-check}
mkdir -p "$OUTDIR/logs" "$OUTDIR/stages" "$OUTDIR/runs"
OUTDIR=$(cd "$OUTDIR" && pwd)
BUDGET=${DEVICE_CHECK_BUDGET_S:-450}   # total wall-clock target (the whole check must stay under 8 minutes)
JOBS=$(nproc 2>/dev/null || echo 4)
T0=$SECONDS
export OMP_WAIT_POLICY=passive
export PATH="/usr/local/cuda/bin:$PATH"
HZ=build/cuda/horizon

left() { echo $((BUDGET - (SECONDS - T0))); }

# report: merges stage records, device info and timings into report.json (python3 is in `make deps`).
report() {
  python3 - "$OUTDIR" "$((SECONDS - T0))" <<'PY' || echo "device-check: could not write report.json" >&2
import json, os, sys, glob
out, elapsed = sys.argv[1], int(sys.argv[2])
rep = {"tool": "tools/device-check.sh", "elapsed_s": elapsed, "stages": {}, "timings": [], "gpu_vs_cpu": []}
for f in sorted(glob.glob(os.path.join(out, "stages", "*.json"))):
    with open(f) as fh:
        s = json.load(fh)
    rep["stages"][s["name"]] = s
info = os.path.join(out, "device.json")
if os.path.exists(info):
    rep["device"] = json.load(open(info))
log = os.path.join(out, "logs", "gpu-tests.log")
if os.path.exists(log):
    for line in open(log, errors="replace"):
        if line.startswith("gpu-vs-cpu "):
            p = line.split()
            rep["gpu_vs_cpu"].append({"case": p[1], "rel_diff": float(p[-1])})
        if line.startswith("device: "):
            rep.setdefault("device", {})["runtime"] = line[8:].strip()
for f in sorted(glob.glob(os.path.join(out, "runs", "*", "summary.json"))):
    name = os.path.basename(os.path.dirname(f))       # e.g. cuda-256
    backend, n = name.rsplit("-", 1)
    s = json.load(open(f))
    rep["timings"].append({"backend": backend, "cells": int(n), "steps": s.get("steps"),
                           "steps_per_second": s.get("steps_per_second"),
                           "seconds_per_step": 1.0 / s["steps_per_second"] if s.get("steps_per_second") else None,
                           "wall_seconds": s.get("wall_seconds"), "threads": s.get("threads"),
                           "mean_u": s.get("mean_u"), "device": s.get("device")})
by = {}
for t in rep["timings"]:
    by.setdefault(t["cells"], {})[t["backend"]] = t
rep["speedup"] = {str(n): b["cpu"]["seconds_per_step"] / b["cuda"]["seconds_per_step"]
                  for n, b in sorted(by.items()) if "cpu" in b and "cuda" in b
                  and b["cpu"]["seconds_per_step"] and b["cuda"]["seconds_per_step"]}
rep["mean_u_rel_diff"] = {str(n): abs(b["cpu"]["mean_u"] - b["cuda"]["mean_u"]) / max(abs(b["cpu"]["mean_u"]), 1e-300)
                          for n, b in sorted(by.items()) if "cpu" in b and "cuda" in b
                          and b["cpu"]["mean_u"] is not None and b["cuda"]["mean_u"] is not None}
rep["ok"] = bool(rep["stages"]) and all(s["status"] == "ok" for s in rep["stages"].values())
json.dump(rep, open(os.path.join(out, "report.json"), "w"), indent=2)
PY
}
trap 'report; echo "device-check: report in $OUTDIR/report.json"' EXIT

# stage NAME TIMEOUT_S CMD...: runs CMD with a timeout, logs to logs/NAME.log, records status and seconds.
stage() {
  local name=$1 t=$2; shift 2
  local l; l=$(left)
  if [ "$l" -lt 20 ]; then
    printf '{"name": "%s", "status": "skipped", "reason": "time budget spent"}\n' "$name" >"$OUTDIR/stages/$name.json"
    echo "device-check: $name skipped (time budget)"; return 1
  fi
  [ "$t" -gt "$l" ] && t=$l
  local s=$SECONDS rc=0
  echo "device-check: $name (timeout ${t}s)"
  timeout --kill-after=10 "$t" "$@" >"$OUTDIR/logs/$name.log" 2>&1 || rc=$?
  local st=ok
  if [ "$rc" -eq 124 ] || [ "$rc" -eq 137 ]; then st=timeout; elif [ "$rc" -ne 0 ]; then st=failed; fi
  printf '{"name": "%s", "status": "%s", "rc": %d, "seconds": %d, "log": "logs/%s.log"}\n' \
    "$name" "$st" "$rc" $((SECONDS - s)) "$name" >"$OUTDIR/stages/$name.json"
  [ "$st" = ok ] || { echo "device-check: $name $st (rc $rc), tail of its log:"; tail -n 20 "$OUTDIR/logs/$name.log"; }
  report
  [ "$st" = ok ]
}

# Device facts (no stage: informational).
{
  echo '{'
  echo "  \"nvidia_smi\": \"$(nvidia-smi --query-gpu=name,memory.total,memory.free,driver_version --format=csv,noheader 2>/dev/null | head -1 | tr -d '"')\","
  echo "  \"nvcc\": \"$(nvcc --version 2>/dev/null | tail -1 | tr -d '"')\","
  echo "  \"cpu\": \"$(grep -m1 'model name' /proc/cpuinfo 2>/dev/null | cut -d: -f2 | sed 's/^ *//' | tr -d '"')\","
  echo "  \"cpu_threads\": $JOBS"
  echo '}'
} >"$OUTDIR/device.json" || true

stage deps 150 make --no-print-directory deps || echo "device-check: deps incomplete, trying the build anyway"
stage configure 90 cmake --preset cuda || exit 1
stage build 300 cmake --build build/cuda -j"$JOBS" --target horizon horizon_gpu_tests || exit 1
# The gpu tests (all of horizon_gpu_tests: diffusion's device engine and mechanics' cuFFT convolution, operator and
# glass example; ctest gpu.backend, gpu.mechanics-convolution, gpu.mechanics): exit 77 means "no device" — a failure
# here, since this script is for a GPU machine.
stage gpu-tests 150 build/cuda/tests/horizon_gpu_tests || true

# Timing: the 3D example's step (inverse-square kernel, cutout, EC + Euler: the fused path) at N^3, cpu vs cuda.
# dt fixed well below the limit so the step count is known; fields off (outputs are not the step); probes on.
DECK=examples/diffusion-3d-cube-cutout/deck.yaml
DT=1e-7
free_mib=$(nvidia-smi --query-gpu=memory.free --format=csv,noheader,nounits 2>/dev/null | head -1 | tr -dc 0-9 || true)
free_mib=${free_mib:-0}
timed_run() {  # backend N steps timeout
  local b=$1 n=$2 steps=$3 t=$4
  local tf; tf=$(python3 -c "print($steps*$DT)")
  stage "time-$b-$n" "$t" "$HZ" run "$DECK" --quiet --force --backend "$b" --threads "$JOBS" --out "$OUTDIR/runs/$b-$n" \
    "discretization.cells=[$n,$n,$n]" "discretization.planner=estimate" "time.dt=$DT" "time.t_final=$tf" \
    "output.fields=false" "output.every=0" || true
}
for n in ${DEVICE_CHECK_SIZES:-128 256 512}; do
  if [ "$n" = 512 ] && [ "$free_mib" -lt 16000 ]; then
    printf '{"name": "time-512", "status": "skipped", "reason": "%s MiB free on the GPU"}\n' "$free_mib" >"$OUTDIR/stages/time-512.json"
    continue
  fi
  case $n in 512) gs=30; cs=2; gt=120; ct=150 ;; 256) gs=100; cs=6; gt=90; ct=120 ;; *) gs=200; cs=20; gt=60; ct=90 ;; esac
  if [ "$(left)" -lt 60 ]; then echo "device-check: stopping timings at ${n}^3 (time budget)"; break; fi
  timed_run cuda "$n" "$gs" "$gt"
  timed_run cpu "$n" "$cs" "$ct"
done
echo "device-check: done in $((SECONDS - T0)) s"
