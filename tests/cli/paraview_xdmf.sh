# Optional: ParaView's XDMFReader opens a 3D diffusion series (tools/paraview_check.py); skipped without pvpython.
source "$(dirname "$0")/../support/cli_common.sh"
PV=$(command -v pvpython || true)
if [ -z "$PV" ]; then echo "skipped: pvpython not installed"; exit 0; fi
if ! command -v xvfb-run >/dev/null; then echo "skipped: pvpython found but xvfb-run (Debian xvfb) is not installed"; exit 0; fi
expect 0 "" -- "$H" run "$SRC/examples/diffusion-3d-cube-cutout/deck.yaml" --out cube -q \
  discretization.cells=[16,16,16] horizon=0.15 time.t_final=0.005 output.every=20 discretization.planner=estimate
# xvfb-run -a can pick a display another job is starting at the same moment: retry once on a random display.
run_pv() { xvfb-run "$@" -s "-screen 0 1024x768x24" "$PV" "$SRC/tools/paraview_check.py" cube/fields.xmf \
  --range -1 2 --png cube/slice.png > pv.log 2>&1; }
run_pv -a || run_pv -n $((200 + RANDOM % 500))
# The reader checks (steps, arrays, bounds, ranges) decide; the picture needs a working Xvfb/GL and is reported only.
if grep -q "paraview_check: data ok" pv.log; then ok; else bad "paraview_check failed:"$'\n'"$(grep -v '^ *[0-9]* *0x' pv.log | tail -20)"; fi
if grep -q "paraview_check: ok" pv.log && [ -s cube/slice.png ]; then echo "slice picture rendered: cube/slice.png"
else echo "note: the slice picture was not rendered (Xvfb/GL problem), the data checks passed"; fi
finish
