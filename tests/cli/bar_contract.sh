# CLI contract for bar decks: run/check/list/--version, overrides, outputs, and every bad-input case (exit 2).
source "$(dirname "$0")/../support/cli_common.sh"
cat > good.yaml <<'YAML'
problem: bar
bar:
  method: vhm
  n: 16
  m: 2
  load: "x^2"
  left:  {type: dirichlet, value: 0}
  right: {type: neumann, value: 1}
exact: "x*(16-x^3)/12"
output: {dir: out/good}
YAML
expect 0 "^horizon [0-9]+\.[0-9]+\.[0-9]+" -- "$H" --version
expect 0 "vhm" -- "$H" list
expect 0 "good.yaml: ok" -- "$H" check good.yaml
[ ! -e out ] && ok || bad "check wrote files"
expect 0 "" -- "$H" run good.yaml -q
for f in deck.resolved.yaml summary.json solution.csv; do [ -f out/good/$f ] && ok || bad "missing out/good/$f"; done
grep -q '"max_relative_error"' out/good/summary.json && ok || bad "summary lacks max_relative_error"
grep -q "length: 1" out/good/deck.resolved.yaml && ok || bad "resolved deck lacks the default length"
grep -q "horizon: 0.125" out/good/deck.resolved.yaml && ok || bad "resolved deck lacks the derived horizon"
# A finished directory needs --force; overrides and --out.
expect 1 "finished run.*--force" -- "$H" run good.yaml -q
expect 0 "" -- "$H" run good.yaml bar.n=32 bar.method=llem --out out/o2 -q
grep -q '"n": 32' out/o2/summary.json && grep -q '"method": "llem"' out/o2/summary.json && ok || bad "overrides not applied"
grep -q "dir: out/o2" out/o2/deck.resolved.yaml && ok || bad "--out not in resolved deck"
# Bad input: exit 2, DECK:LINE: key.path: message, and nothing written.
bad_case() {  # name pattern yaml-edit...
  local name="$1" pat="$2"; shift 2
  sed "$@" good.yaml > "$name.yaml"
  sed -i "s#out/good#out/$name#" "$name.yaml"
  expect 2 "$pat" -- "$H" run "$name.yaml" -q
  [ ! -e "out/$name" ] && ok || bad "$name: output written for a bad deck"
}
bad_case typo      "^typo.yaml:4: bar.methd: unknown key 'methd' \(did you mean 'method'\?\)" -e 's/  method: vhm/  method: vhm\n  methd: edm/'
bad_case toplevel  "typo2?.*unknown key 'outptu'|toplevel.yaml:[0-9]+: outptu: unknown key" -e 's/^output:/outptu:/'
bad_case badmethod "^badmethod.yaml:3: bar.method: expected one of llem \| edm \| edm1 \| edm2 \| vhm, got 'vhn'" -e 's/method: vhm/method: vhn/'
bad_case badtype   "^badtype.yaml:4: bar.n: expected an integer, got 'sixteen'" -e 's/n: 16/n: sixteen/'
bad_case badm      "bar.m: expected an integer, got '2.5'" -e 's/m: 2/m: 2.5/'
bad_case zerom     "m = 0: expected an integer >= 1" -e 's/m: 2/m: 0/'
bad_case negEA     "bar.EA: expected EA > 0" -e 's/method: vhm/method: vhm\n  EA: -1/'
bad_case expr      "^expr.yaml:6: bar.load: expression 'x\^\^2' does not parse" -e 's/"x^2"/"x^^2"/'
bad_case unknownvar "bar.load: expression 'y\+1' does not parse.*variables: x, h, delta" -e 's/"x^2"/"y+1"/'
bad_case exactbad  "exact: expression .* does not parse" -e 's#"x\*(16-x^3)/12"#"x*(16-x^3/12"#'
bad_case neumann2  "Neumann at both ends is singular" -e 's/type: dirichlet/type: neumann/'
bad_case badbc     "bar.left.type: expected one of dirichlet \| neumann, got 'fixed'" -e 's/type: dirichlet/type: fixed/'
bad_case inconsistent "inconsistent: horizon = 0.3 but m\*length/n = 0.125" -e 's/m: 2/m: 2\n  horizon: 0.3/'
bad_case nonint    "n = m\*length/horizon = 6.66.* is not an integer" -e 's/n: 16/horizon: 0.3/'
bad_case onlyone   "give two of bar.n, bar.m and bar.horizon" -e '/m: 2/d'
bad_case toolong   "longer than the bar" -e 's/m: 2/m: 20/'
bad_case missing   "bar.load: required key is missing" -e '/load:/d'
bad_case noproblem "problem: expected one of bar" -e 's/problem: bar/problem: beam/'
bad_case errnodes  "error.to: gives node 17" -e 's/^exact:/error: {to: "n+1"}\nexact:/'
bad_case studybad  "study.values\[1\]: .*not an integer|study.values: .*not an integer" -e 's/^exact:/study: {vary: horizon, values: [0.25, 0.3]}\nexact:/'
printf 'problem: bar\nbar: [1, 2\n' > syntax.yaml
expect 2 "^syntax.yaml:[0-9]+: YAML syntax error" -- "$H" run syntax.yaml -q
expect 2 "cannot open the deck file" -- "$H" run missing-file.yaml -q
expect 2 "override.*expected key.path=value" -- "$H" run good.yaml -q notanoverride
expect 2 "override: bar.n: expected an integer, got 'abc'" -- "$H" run good.yaml -q bar.n=abc
expect 2 "unknown key 'nn'" -- "$H" run good.yaml -q bar.nn=3
expect 2 "" -- "$H" run
expect 2 "" -- "$H" frobnicate
finish
