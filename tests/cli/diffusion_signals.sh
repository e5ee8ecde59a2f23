# Ctrl-C/SIGTERM on a diffusion run: exit 130/143, summary "interrupted", a checkpoint; restart equals an uninterrupted run.
source "$(dirname "$0")/../support/cli_common.sh"
DECK="$SRC/examples/diffusion-1d-dirichlet/deck.yaml"
# A 1D run of some seconds: 2^12 nodes, 12000 steps, errors against the exact solution every step, no field output.
ARGS=(discretization.cells=[4096] discretization.planner=estimate time.t_final=200 output.every=0 threads=1)
START=$(date +%s)
# start_and_signal SIG OUT: starts the run, sends SIG after about 1 s, returns the exit code in $rc.
start_and_signal() {
  "$H" run "$DECK" --out "$2" -q "${ARGS[@]}" > "$2.log" 2>&1 &
  local pid=$!
  sleep 1
  kill -s "$1" "$pid" 2>/dev/null
  wait "$pid"; rc=$?
}
json() { /usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))$2)" "$1"; }

start_and_signal INT a
if [ "$rc" = 130 ]; then ok; else bad "SIGINT: exit $rc (expected 130): $(cat a.log)"; fi
[ "$(json a/summary.json '["status"]')" = interrupted ] && ok || bad "SIGINT: summary status is not interrupted"
[ "$(json a/summary.json '["exit_code"]')" = 130 ] && ok || bad "SIGINT: summary exit_code is not 130"
[ -f a/checkpoint_interrupted.h5 ] && ok || bad "SIGINT: no checkpoint_interrupted.h5"
STEP=$(json a/summary.json '["steps"]')
TOTAL=$(json a/summary.json '["steps_total"]')
[ "$STEP" -gt 0 ] && [ "$STEP" -lt "$TOTAL" ] && ok || bad "SIGINT: stopped at step $STEP of $TOTAL (expected inside the run)"

# Restart from the checkpoint into a new directory, and an uninterrupted run: the final fields agree bit for bit.
expect 0 "" -- "$H" run "$DECK" --out b -q "${ARGS[@]}" --restart a/checkpoint_interrupted.h5
expect 0 "" -- "$H" run "$DECK" --out c -q "${ARGS[@]}"
[ "$(json b/summary.json '["status"]')" = completed ] && ok || bad "restart did not complete"
[ "$(json b/summary.json '["restarted_from_step"]')" = "$STEP" ] && ok || bad "restart did not start at step $STEP"
FINAL=$(printf 'field_%06d.csv' "$TOTAL")
if [ -f "b/$FINAL" ] && cmp -s "b/$FINAL" "c/$FINAL"; then ok; else bad "restarted $FINAL differs from the uninterrupted run"; fi
for key in '["max_relative_error"]' '["mean_u"]' '["probes"]'; do
  [ "$(json b/summary.json "$key")" = "$(json c/summary.json "$key")" ] && ok || bad "summary$key differs after restart"
done

start_and_signal TERM d
if [ "$rc" = 143 ]; then ok; else bad "SIGTERM: exit $rc (expected 143): $(cat d.log)"; fi
[ "$(json d/summary.json '["status"]')" = interrupted ] && [ "$(json d/summary.json '["exit_code"]')" = 143 ] && ok \
  || bad "SIGTERM: summary not interrupted/143"
[ -f d/checkpoint_interrupted.h5 ] && ok || bad "SIGTERM: no checkpoint_interrupted.h5"
echo "diffusion_signals: $(( $(date +%s) - START )) s"
finish
