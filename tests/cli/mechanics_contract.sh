# CLI contract for mechanics decks: run/check/schema, outputs, and bad-input cases (exit 2 naming the deck key).
source "$(dirname "$0")/../support/cli_common.sh"
cat > good.yaml <<'YAML'
problem: mechanics
horizon: 0.15
material: {model: bond_based, E: 1.0, rho: 1.0}
domain:
  omega: {lo: [0, 0], hi: [1, 0.5]}
boundary:
  x-: {type: displacement, value: [0, 0]}
  x+: {type: traction, value: [0.01, 0]}
discretization: {cells: [28, 16]}
time: {integrator: verlet, t_final: 0.5}
output: {dir: out/good, every: 10}
YAML
expect 0 "good.yaml: ok" -- "$H" check good.yaml
[ ! -e out ] && ok || bad "check wrote files"
expect 0 "mechanics" -- "$H" list
expect 0 "material.model" -- "$H" schema mechanics
expect 0 "" -- "$H" run good.yaml -q
for f in deck.resolved.yaml summary.json energy_history.csv fields.h5 fields.xmf; do
  [ -f out/good/$f ] && ok || bad "missing out/good/$f"
done
for k in '"max_damage"' '"energy"' '"kinetic"' '"elastic"' '"fracture"' '"dt_limit"' '"threads_requested"' \
         '"step_cost"' '"peak_rss_bytes"'; do
  grep -q "$k" out/good/summary.json && ok || bad "summary lacks $k"
done
# The summary lists the run's files (what --force removes next time).
python3 - out/good/summary.json <<'PY' && ok || bad "summary files list"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["status"] == "completed", s["status"]
for f in ("deck.resolved.yaml", "energy_history.csv", "fields.h5", "fields.xmf"):
    assert f in s["files"], (f, s["files"])
PY
# A static deck has no restart: exit 2 before anything is written.
sed -e 's/integrator: verlet/integrator: static/' -e 's#out/good#out/static#' good.yaml > static.yaml
expect 2 "--restart x.h5: the mechanics problem has no restart" -- "$H" run static.yaml -q --restart x.h5
[ ! -e out/static ] && ok || bad "a static --restart wrote its output directory"
# Checkpoint and restart with fracture: the continued run ends bit for bit where the uninterrupted one did.
cat > frac.yaml <<'YAML'
problem: mechanics
horizon: 0.15
material: {model: bond_based, E: 1.0, rho: 1.0, G0: 2e-4}
domain:
  omega: {lo: [0, 0], hi: [1, 0.5]}
  precracks: [{lo: [-1, 0.24], hi: [0.3, 0.26]}]
boundary:
  x-: {type: displacement, value: [0, 0]}
  y+: {type: traction, value: [0, 0.02]}
  y-: {type: traction, value: [0, -0.02], treatment: body_force}
discretization: {cells: [28, 16]}
time: {integrator: verlet, t_final: 3}
output: {dir: out/fracA, every: 20, checkpoint_every: 25, keep_checkpoints: 0}
YAML
expect 0 "" -- "$H" run frac.yaml -q
cp -r out/fracA out/fracB
expect 0 "" -- "$H" run frac.yaml --out out/fracB --restart out/fracB/checkpoint_000025.h5 -q --force
python3 - out/fracA/summary.json out/fracB/summary.json <<'PY' && ok || bad "restart differs from the uninterrupted run"
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
assert b["restarted_from_step"] == 25 and a["steps"] == b["steps"], (a["steps"], b["steps"])
assert a["energy"] == b["energy"] and a["broken_nodes"] == b["broken_nodes"] > 0, (a["energy"], b["energy"])
PY
# The restart in place continued the run's files: the series holds every output of the uninterrupted run, the
# checkpoint it restarted from is kept.
[ -f out/fracB/checkpoint_000025.h5 ] && ok || bad "the restart in place removed its checkpoint"
[ "$(grep -c '<Time Value' out/fracA/fields.xmf)" = "$(grep -c '<Time Value' out/fracB/fields.xmf)" ] && ok \
  || bad "the restart in place lost outputs of its series: $(grep -c '<Time Value' out/fracA/fields.xmf) vs $(grep -c '<Time Value' out/fracB/fields.xmf)"
grep -q checkpoint_000025.h5 out/fracB/summary.json && ok || bad "the continued summary does not list the kept checkpoint"
# ... and its energy history: the rows through the checkpoint's step kept, the rest recomputed, the same bytes.
cmp -s out/fracA/energy_history.csv out/fracB/energy_history.csv && ok || bad "the restart in place lost energy_history.csv rows"
bad_case() {  # name pattern yaml-edit...
  local name="$1" pat="$2"; shift 2
  sed "$@" good.yaml > "$name.yaml"
  sed -i "s#out/good#out/$name#" "$name.yaml"
  expect 2 "$pat" -- "$H" run "$name.yaml" -q
  [ ! -e "out/$name" ] && ok || bad "$name: output written for a bad deck"
}
# backend: cuda: without CUDA compiled in an input error naming the key; compiled in but no device a runtime error
# (exit 1, no silent cpu run); with a device the run (tests/gpu/test_gpu_mechanics.cpp compares it with cpu).
if "$H" list | grep -qE '^backends:.*\bcuda\b'; then
  sed -e 's/^time:/backend: cuda\ntime:/' -e 's#out/good#out/cuda#' good.yaml > cuda.yaml
  if "$H" run cuda.yaml -q >cuda.log 2>&1; then
    grep -q '"backend": "cuda"' out/cuda/summary.json && ok || bad "backend cuda: the summary does not say cuda"
  else
    expect 1 "no usable CUDA device" -- "$H" run cuda.yaml -q --force
  fi
else
  bad_case cuda   "backend: backend cuda: backend 'cuda' is not compiled into this horizon" -e 's/^time:/backend: cuda\ntime:/'
fi
bad_case model    "material.model: expected one of bond_based \| state_based" -e 's/bond_based/bond/'
bad_case nubond   "material.nu: a bond-based solid has nu = 1/3" -e 's/rho: 1.0}/rho: 1.0, nu: 0.3}/'
bad_case nustate  "material.nu: required key is missing" -e 's/bond_based/state_based/'
bad_case integ    "time.integrator: expected one of verlet \| static" -e 's/integrator: verlet/integrator: euler/'
bad_case facetype "boundary.x-.type: expected one of free \| displacement \| traction" -e 's/type: displacement/type: fixed/'
bad_case veclen   "boundary.x\+.value: expected a list of 2 expressions" -e 's/value: \[0.01, 0\]/value: [0.01]/'
bad_case face     "boundary.w-: a 2D deck has the faces" -e 's/  x-:/  w-:/'
bad_case dtbig    "time.dt: time.dt = 10 exceeds the velocity-Verlet stability limit" -e 's/t_final: 0.5}/t_final: 0.5, dt: 10}/'
bad_case E        "material.E: expected a number > 0" -e 's/E: 1.0/E: -1/'
bad_case adrverl  "solver.method: solver.method is for time.integrator: static" -e 's/^time:/solver: {method: adr}\ntime:/'
bad_case adrname  "solver.method: expected one of gmres \| adr" -e 's/integrator: verlet/integrator: static/' -e 's/^time:/solver: {method: cg}\ntime:/'
bad_case rounds   "fracture.max_rounds: expected an integer in \[1, 1e\+06\], got 0" -e 's/^time:/fracture: {max_rounds: 0}\ntime:/'
bad_case floatG0  "precision: precision: float is for elastic runs" -e 's/rho: 1.0}/rho: 1.0, G0: 1}/' -e 's/^time:/precision: float\ntime:/'
bad_case floatst  "precision: precision: float is for time.integrator: verlet" -e 's/integrator: verlet/integrator: static/' -e 's/^time:/precision: float\ntime:/'
bad_case body     "body_force: expected a list of 2 expressions" -e 's/^time:/body_force: [1, 2, 3]\ntime:/'
bad_case expr     "does not parse" -e 's/^time:/body_force: ["x^^2", 0]\ntime:/'
bad_case cutall   "domain.cutouts: the cutouts cover every node of Omega" \
  -e 's/hi: \[1, 0.5\]}/hi: [1, 0.5]}\n  cutouts: [{shape: sphere, center: [0.5, 0.25], radius: 5}]/'
bad_case nonode   "domain.omega: the Omega box holds no node of the grid \(increase discretization.cells, or reduce horizon" -e 's/horizon: 0.15/horizon: 5/'
bad_case fftsize  "discretization.fft_size: expected one of exact \| friendly" -e 's/cells: \[28, 16\]}/cells: [28, 16], fft_size: fast}/'
bad_case fftper   "discretization.fft_size: a periodic domain is its own box" \
  -e 's/cells: \[28, 16\]}/cells: [28, 16], fft_size: friendly}/' -e 's/hi: \[1, 0.5\]}/hi: [1, 0.5]}\n  periodic: true/' \
  -e '/x-:/d' -e '/x+:/d' -e 's/^boundary:/boundary: {}/'
# Loads beyond double's range: a runtime error (exit 1) that says what overflowed, not the time step when the solve is
# static or dt is within the stability limit.
sed -e 's/value: \[0.01, 0\]/value: [1e300, 0]/' -e 's#out/good#out/overflow#' good.yaml > overflow.yaml
expect 1 "time.dt = .* is within the stability limit .*, so check the loads" -- "$H" run overflow.yaml -q
sed -i -e 's/integrator: verlet/integrator: static/' overflow.yaml
expect 1 "the static solve overflowed \\(check the loads" -- "$H" run overflow.yaml -q --force
# fft_size: friendly grows the box to 7-smooth node counts (34 x 17 -> 35 x 18) at the same spacing: the fracture
# run equals the exact box's to round-off of the transforms, at the same dt (the automatic dt differs by ~1e-3: the
# symbol's maximum is sampled on the box's frequencies).
sed -e 's/cells: \[28, 16\]/cells: [34, 17]/' -e 's/t_final: 3}/t_final: 1.5, dt: 0.07}/' -e 's#out/fracA#out/fftE#' frac.yaml > fftE.yaml
sed -e 's/cells: \[34, 17\]}/cells: [34, 17], fft_size: friendly}/' -e 's#out/fftE#out/fftF#' fftE.yaml > fftF.yaml
expect 0 "" -- "$H" run fftE.yaml -q
expect 0 "" -- "$H" run fftF.yaml -q
python3 - out/fftE/summary.json out/fftF/summary.json <<'PY' && ok || bad "fft_size friendly differs from exact"
import json, sys
e, f = (json.load(open(p)) for p in sys.argv[1:3])
assert e["cells"] == [34, 17] and f["cells"] == [35, 18], (e["cells"], f["cells"])
assert e["spacing"] == f["spacing"] and e["steps"] == f["steps"] and e["nodes"]["omega"] == f["nodes"]["omega"]
assert e["max_damage"] == f["max_damage"] and e["max_damage"] > 0, (e["max_damage"], f["max_damage"])
for k in ("kinetic", "elastic", "external_work"):
    a, b = e["energy"][k], f["energy"][k]
    assert abs(a - b) <= 1e-9 * abs(a), (k, a, b)
PY
# precision: float (the force's FFT path in fftwf): the elastic run's energies within 1e-5 relative of double's, and the
# summary says which precision ran.
sed -e 's/^time:/precision: float\ntime:/' -e 's#out/good#out/goodF#' good.yaml > goodF.yaml
expect 0 "" -- "$H" run goodF.yaml -q
python3 - out/good/summary.json out/goodF/summary.json <<'PY' && ok || bad "precision float differs from double"
import json, sys
d, f = (json.load(open(p)) for p in sys.argv[1:3])
assert d["precision"] == "double" and f["precision"] == "float", (d["precision"], f["precision"])
assert d["steps"] == f["steps"]
for k in ("kinetic", "elastic"):
    a, b = d["energy"][k], f["energy"][k]
    assert a > 0 and abs(a - b) <= 1e-5 * abs(a) and a != b, (k, a, b)
PY
# A float run restarted from its checkpoint ends bit for bit where the uninterrupted float run did.
sed -e 's/t_final: 0.5}/t_final: 1}/' -e 's#every: 10}#every: 10, checkpoint_every: 10, keep_checkpoints: 0}#' \
  -e 's#out/goodF#out/floatA#' goodF.yaml > floatA.yaml
expect 0 "" -- "$H" run floatA.yaml -q
cp -r out/floatA out/floatB
expect 0 "" -- "$H" run floatA.yaml --out out/floatB --restart out/floatB/checkpoint_000010.h5 -q --force
python3 - out/floatA/summary.json out/floatB/summary.json <<'PY' && ok || bad "float restart differs from the uninterrupted float run"
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
assert a["precision"] == b["precision"] == "float"
assert b["restarted_from_step"] == 10 and a["steps"] == b["steps"] and a["energy"] == b["energy"], (a["energy"], b["energy"])
PY
finish
