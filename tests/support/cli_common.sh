# Shared helpers for the CLI contract tests: $1 = horizon binary, $2 = scratch dir, $3 = source dir.
set -u
H="$1"; SCRATCH="$2"; SRC="$3"
rm -rf "$SCRATCH"; mkdir -p "$SCRATCH"; cd "$SCRATCH"
fails=0; passes=0
ok()   { passes=$((passes+1)); }
bad()  { echo "FAIL: $*"; fails=$((fails+1)); }
# expect CODE PATTERN -- command...: runs the command, checks the exit code and that stderr+stdout match PATTERN.
expect() {
  local code="$1" pat="$2"; shift 3
  local out; out=$("$@" 2>&1); local rc=$?
  if [ "$rc" != "$code" ]; then bad "exit $rc (expected $code): $*"$'\n'"$out"; return; fi
  if [ -n "$pat" ] && ! grep -qE -- "$pat" <<<"$out"; then bad "output does not match /$pat/: $*"$'\n'"$out"; return; fi
  ok
}
finish() { echo "$passes passed, $fails failed"; [ "$fails" = 0 ]; }
