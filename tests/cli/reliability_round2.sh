# Reliability, round two (issue 12): thread bounds, deck size and key floods, NaN/inf in bar expressions, duplicate
# keys, command-line errors that write nothing, --force clearing exactly the previous run, messages that name the
# right key, and SIGINT during a bar study. Every case is listed in docs/reliability.md ("Adversarial inputs").
source "$(dirname "$0")/../support/cli_common.sh"
D1="$SRC/examples/diffusion-1d-dirichlet/deck.yaml"
D2="$SRC/examples/diffusion-2d-nonlinear/deck.yaml"
json() { /usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))$2)" "$1"; }
ms_since() { echo $(( ($(date +%s%N) - $1) / 1000000 )); }
cat > bar.yaml <<'YAML'
problem: bar
bar:
  method: vhm
  m: 2
  horizon: 0.25
  load: "x^2"
  left:  {type: dirichlet, value: 0}
  right: {type: neumann, value: 1}
exact: "x*(16-x^3)/12"
output: {dir: out/bar}
YAML

# --- 1. threads: one bound (4096) for --threads and the deck key, in check and run; the count used is capped.
for cmd in check run; do
  expect 2 "override: threads: expected an integer in \[0, 4096\], got 70000" -- "$H" $cmd "$D2" threads=70000
  expect 2 "threads: expected an integer in \[0, 4096\], got -1" -- "$H" $cmd "$D2" threads=-1
done
expect 2 "--threads: Value 5000 not in range 1 to 4096" -- "$H" run "$D2" --threads 5000
[ ! -e out ] && ok || bad "a refused threads value wrote output"
t0=$(date +%s%N)
expect 0 "" -- "$H" run "$D2" --out t4096 -q threads=4096 time.t_final=0.08 output.every=0 discretization.planner=estimate
ms=$(ms_since "$t0")
[ "$ms" -lt 20000 ] && ok || bad "threads=4096 (8 steps) took $ms ms"
[ "$(json t4096/summary.json '["threads_requested"]')" = 4096 ] && ok || bad "summary lacks threads_requested = 4096"
used=$(json t4096/summary.json '["threads"]')
[ "$used" -ge 1 ] && [ "$used" -le "$(nproc)" ] && ok || bad "threads used = $used, more than the $(nproc) CPUs"

# --- 3. Deck size and key floods: refused at once, exit 2.
t0=$(date +%s%N)
expect 2 "^/dev/zero: the deck is larger than 16 MiB, the limit for a deck file" -- "$H" check /dev/zero
expect 2 "the deck is larger than 16 MiB" -- bash -c "yes 'a: 1' | '$H' check /dev/stdin"
[ "$(ms_since "$t0")" -lt 10000 ] && ok || bad "refusing /dev/zero and an endless pipe took $(ms_since "$t0") ms"
mkdir -p adir
expect 2 "^adir: is a directory, expected a deck file \(YAML\)" -- "$H" check adir
expect 2 "^adir: is a directory" -- "$H" run adir -q
/usr/bin/python3 - <<'PY'
import itertools, string
alpha = string.ascii_letters + string.digits
def names():
    for n in range(1, 5):
        for t in itertools.product(alpha, repeat=n):
            if not t[0].isdigit():
                yield "".join(t)
g = names()
with open("flood-flow.yaml", "w") as f:  # 3,000,000 keys, 14.8 MB: under the size limit
    f.write("{problem: bar," + ",".join(next(g) for _ in range(3000000)) + "}\n")
g = names()
with open("flood-block.yaml", "w") as f:
    f.write("problem: bar\n" + "".join(next(g) + ": 1\n" for _ in range(1500000)))
PY
for f in flood-flow flood-block; do
  t0=$(date +%s%N)
  expect 2 "$f.yaml:[0-9]+: .*more than 10000 keys" -- "$H" check "$f.yaml"
  ms=$(ms_since "$t0"); echo "$f ($(stat -c %s "$f.yaml") bytes): refused in $ms ms"
  [ "$ms" -lt 10000 ] && ok || bad "$f: refusing took $ms ms (reading it whole took 25 s)"
done

# --- 4. NaN/inf in bar expressions: check and run refuse them (exit 2, key and point named); a non-finite solution at
# run time is a failed run (exit 1).
for cmd in check run; do
  expect 2 "override: bar.load: expression '1/0' gives inf .* at node i = 1 \(x = 0.125" -- "$H" $cmd bar.yaml "bar.load=1/0"
  expect 2 "bar.load: expression 'sqrt\(-1\)' gives nan" -- "$H" $cmd bar.yaml "bar.load=sqrt(-1)"
  expect 2 "bar.right.value: expression '1/0' gives inf" -- "$H" $cmd bar.yaml "bar.right.value=1/0"
  expect 2 "exact: expression '0/0' gives nan" -- "$H" $cmd bar.yaml "exact=0/0"
done
[ ! -e out ] && ok || bad "a refused bar deck wrote output"
expect 1 "horizon: error: the solution is not finite at node .*check bar.load" -- "$H" run bar.yaml --out nanrun -q \
  bar.load=1e308 bar.EA=1e-300
[ "$(json nanrun/summary.json '["status"]')" = failed ] && ok || bad "non-finite bar solution: status is not failed"

# --- 5. Duplicate keys: exit 2 at the second occurrence.
printf 'problem: bar\nbar:\n  method: vhm\n  n: 8\n  m: 2\n  n: 16\n' > dup.yaml
expect 2 "^dup.yaml:6: bar.n: duplicate key 'n' \(first at line 4\)" -- "$H" check dup.yaml
printf 'problem: bar\nbar: {method: vhm, m: 2, m: 1}\n' > dupflow.yaml
expect 2 "^dupflow.yaml:2: bar.m: duplicate key 'm' \(first at line 2\)" -- "$H" run dupflow.yaml -q

# --- 13. Command-line values that write nothing.
expect 2 "^--out: expected a directory name, got an empty string" -- "$H" run bar.yaml --out "" -q
[ ! -e out ] && ok || bad "--out \"\" wrote out/"
expect 2 "^--backend nonsense: unknown backend \(expected one of: auto, cpu, mpi, cuda\)" \
  -- "$H" run "$D1" --out nb -q --backend nonsense
[ ! -e nb ] && ok || bad "--backend nonsense wrote its output directory"
expect 2 "^--restart x.h5: the bar problem has no restart" -- "$H" run bar.yaml --out br -q --restart x.h5
[ ! -e br ] && ok || bad "a bar --restart wrote its output directory"

# --- 12. --force removes exactly the files the previous summary lists.
expect 0 "" -- "$H" run "$D1" --out f -q threads=1 output.every=5 discretization.planner=estimate
before=$(ls f | grep -c '^field_')
[ "$before" -gt 2 ] && ok || bad "the first run wrote $before field files"
grep -q '"field_000005.csv"' f/summary.json && grep -q '"fields.h5"' f/summary.json && grep -q '"deck.resolved.yaml"' f/summary.json \
  && ok || bad "summary.json does not list the run's files"
echo mine > f/notes.txt
expect 0 "" -- "$H" run "$D1" --out f -q --force threads=1 output.every=0 discretization.planner=estimate
after=$(ls f | grep -c '^field_')
[ "$after" = 2 ] && ok || bad "after --force with output.every=0: $after field files (expected the new run's 2): $(ls f)"
[ -f f/notes.txt ] && ok || bad "--force removed a file Horizon did not write"

# --- 16. Messages that name the right key and cause; echoed user text is escaped and cut.
expect 2 "override: diffusivity: the operator's spectral radius .* = inf is not a finite positive number" -- "$H" check "$D1" diffusivity=1e308
expect 2 "override: nonlinear.f: max \|f\| max \|h\| over the grid with u0 is inf x 1: not finite" -- "$H" check "$D2" "nonlinear.f=exp(1000*u)"
expect 2 "bar.load: expression 'foo\(x\)' does not parse: unknown function 'foo' \(functions: abs, " -- "$H" check bar.yaml "bar.load=foo(x)"
expect 2 "override: bar.horizon: horizon = -0.25: expected a horizon > 0" -- "$H" check bar.yaml bar.horizon=-0.25
expect 2 "override: bar.n: n = 1e\+11 is too large \(at most 100000000\)" -- "$H" check bar.yaml bar.horizon=null bar.n=1e11
printf 'problem: bar\nbar:\n  method: "vh\\0m\\x1b"\n' > nul.yaml
expect 2 "bar.method: expected one of .*, got 'vh\\\\0m\\\\x1B'" -- "$H" check nul.yaml
/usr/bin/python3 -c "print('problem: bar\nbar:\n  method: vhm\n  n: 8\n  m: 2\n  load: \"' + 'x+' * 200000 + 'q\"')" > long.yaml
out=$("$H" check long.yaml 2>&1); rc=$?
[ "$rc" = 2 ] && [ "${#out}" -lt 600 ] && grep -q "(400001 characters)' does not parse: unknown name 'q'" <<<"$out" && ok \
  || bad "a 400 KB expression: exit $rc, message of ${#out} characters: ${out:0:300}"

# --- 10. SIGINT during a bar study: status interrupted, exit 130, lock removed, the finished runs in study.csv.
"$H" run bar.yaml --out sig -q bar.horizon=null bar.n=100000 \
  "study={vary: n, values: [100000, 100000, 100000, 100000, 100000, 100000, 100000, 100000, 100000, 100000, 100000, 100000]}" &
pid=$!
for _ in $(seq 600); do [ -f sig/study.csv ] && break; sleep 0.1; done  # the first run has finished
[ -f sig/study.csv ] && ok || bad "the bar study wrote no study.csv within 60 s"
kill -INT "$pid"; wait "$pid"; rc=$?
[ "$rc" = 130 ] && ok || bad "SIGINT during a bar study: exit $rc (expected 130)"
[ "$(json sig/summary.json '["status"]')" = interrupted ] && ok || bad "SIGINT during a bar study: status is not interrupted"
[ ! -e sig/.horizon.lock ] && ok || bad "SIGINT during a bar study: lock left"
grep -q "study.csv holds the" sig/summary.json && ok || bad "the interrupted summary does not say what finished"
# --- time.lift: box (the exact box solution under BDF2): accepted where it applies, refused at its key where not.
D3="$SRC/examples/diffusion-3d-cube-cutout/deck.yaml"
L3=(discretization.cells=[24,24,24] time.integrator=bdf2 time.dt=0.05 time.rtol=5e-3 time.atol=5e-5 time.lift=box
    time.t_final=0.05 reference=null output.fields=false output.slices=false)
expect 0 "" -- "$H" run "$D3" "${L3[@]}" --out lift -q
[ "$(json lift/summary.json '["status"]')" = completed ] && ok || bad "a lifted run did not complete"
expect 2 "time.lift: box applies to time.integrator: bdf2 only" -- "$H" check "$D3" "${L3[@]}" time.integrator=rkl2
expect 2 "time.lift: box needs an initial condition that varies along the Dirichlet axis z only \\(it depends on x\\)" \
  -- "$H" check "$D3" "${L3[@]}" initial=x
expect 2 "time.lift: box needs boundary.mirror: nearest" -- "$H" check "$D3" "${L3[@]}" boundary.mirror=interpolate
expect 2 "time.lift: expected one of none \\| box" -- "$H" check "$D3" "${L3[@]}" time.lift=yes
# --- output.times: a lifted float run with free steps lands on the listed times (probe rows there), bad lists exit 2.
expect 0 "" -- "$H" run "$D3" "${L3[@]}" precision=float time.dt=0.05 "output.times=[0.01,0.03]" --out times -q
for t in 0.01 0.03 0.05; do
  /usr/bin/python3 -c "import csv,sys; sys.exit(0 if any(abs(float(r['t']) - $t) < 1e-12 for r in csv.DictReader(open('times/probes.csv'))) else 1)" \
    && ok || bad "output.times: no probe row at t = $t"
done
expect 2 "output.times: expected ascending times, got 0.01 after 0.03 \\(entry 1\\)" -- "$H" check "$D3" "${L3[@]}" "output.times=[0.03,0.01]"
expect 2 "output.times: expected times in \\(0, time.t_final = 0.05\\], got 0.2 \\(entry 0\\)" -- "$H" check "$D3" "${L3[@]}" "output.times=[0.2]"
finish
