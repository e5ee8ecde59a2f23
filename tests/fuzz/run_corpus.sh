#!/usr/bin/env bash
# Runs the fuzz binary once over every file in the given directories (regression corpus + seeds); fails on any crash.
set -euo pipefail
bin=$1; shift
files=()
for dir in "$@"; do
  [ -d "$dir" ] || continue
  while IFS= read -r -d '' f; do files+=("$f"); done < <(find "$dir" -type f ! -name 'README*' -print0 | sort -z)
done
if [ ${#files[@]} -eq 0 ]; then echo "run_corpus: no inputs in $*" >&2; exit 1; fi
echo "run_corpus: ${#files[@]} inputs"
exec "$bin" -timeout=20 -rss_limit_mb=2048 "${files[@]}"
