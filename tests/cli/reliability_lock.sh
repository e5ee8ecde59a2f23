# Two processes on one output directory: the second is refused (exit 2, the holder's PID named) while the first
# runs; a lock left by a killed process (kill -9) is taken over by the next run.
source "$(dirname "$0")/../support/cli_common.sh"
DECK="$SRC/examples/diffusion-1d-dirichlet/deck.yaml"
# A 1D run of several seconds (as in diffusion_signals.sh); it is held with SIGSTOP while the second one tries.
ARGS=(discretization.cells=[4096] discretization.planner=estimate time.t_final=200 output.every=0 threads=1)
"$H" run "$DECK" --out shared -q "${ARGS[@]}" > first.log 2>&1 &
pid=$!
for _ in $(seq 1 200); do [ -s shared/.horizon.lock ] && break; sleep 0.05; done
kill -STOP "$pid"
[ "$(cat shared/.horizon.lock 2>/dev/null)" = "$pid" ] && ok || bad "the lock file does not hold the first run's PID $pid"
expect 2 "output directory shared is in use by Horizon process $pid \(lock file shared/.horizon.lock\)" \
  -- "$H" run "$DECK" --out shared -q "${ARGS[@]}" time.t_final=1
expect 2 "in use by Horizon process $pid" -- "$H" run "$DECK" --out shared -q --force "${ARGS[@]}" time.t_final=1
[ ! -e shared/summary.json ] && ok || bad "the refused run wrote a summary"
# Kill the holder hard: its lock file stays behind, but the kernel released the lock.
kill -KILL "$pid"
wait "$pid" 2>/dev/null
[ -e shared/.horizon.lock ] && ok || bad "kill -9 left no lock file (the takeover below is not tested)"
expect 0 "" -- "$H" run "$DECK" --out shared -q "${ARGS[@]}" time.t_final=1
[ "$(/usr/bin/python3 -c "import json; print(json.load(open('shared/summary.json'))['status'])")" = completed ] && ok \
  || bad "the run after the takeover did not complete"
[ ! -e shared/.horizon.lock ] && ok || bad "lock left behind after a completed run"
# A lock file naming a process that does not exist (written by hand): taken over too.
mkdir -p stale && echo 999999999 > stale/.horizon.lock
expect 0 "" -- "$H" run "$DECK" --out stale -q "${ARGS[@]}" time.t_final=1
[ -f stale/summary.json ] && [ ! -e stale/.horizon.lock ] && ok || bad "stale lock not taken over"
finish
