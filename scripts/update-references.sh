#!/usr/bin/env bash
# Regenerates the reference voxel maps under tests/reference/ from cases.txt. Run it
# only when a change of results is intended, and say why in the commit.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/cdpr-wfw
while IFS=$'\t' read -r name args; do
  [[ -z "$name" || "$name" == \#* ]] && continue
  # shellcheck disable=SC2086
  "$bin" $args --quiet -o "tests/reference/$name.csv" 2>/dev/null
  echo "tests/reference/$name.csv: $(($(wc -l <"tests/reference/$name.csv") - 1)) rows"
done <tests/reference/cases.txt
