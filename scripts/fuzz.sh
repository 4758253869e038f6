#!/usr/bin/env bash
# Runs every fuzz target (tests/fuzz_*.rs) with CASES cases each, in release mode:
#   scripts/fuzz.sh [CASES] [SEED]      (default 100000 cases, seed 0)
# Each target prints its counts (accepted, rejected, failed), its slowest case and
# its largest allocation; a failing case is reported with its index and input, and
# reproduces with the same CASES-independent FUZZ_SEED (case i of a target draws
# from its own stream). The normal test command runs the same targets with 5000.
set -euo pipefail
cd "$(dirname "$0")/.."
cases="${1:-100000}"
seed="${2:-0}"
targets=()
for file in tests/fuzz_*.rs; do
  targets+=(--test "$(basename "$file" .rs)")
done
echo "== fuzz: $(( ${#targets[@]} / 2 )) targets x $cases cases (FUZZ_SEED=$seed, release)"
start=$(date +%s)
FUZZ_CASES="$cases" FUZZ_SEED="$seed" cargo test --release --no-fail-fast "${targets[@]}" -- \
  --nocapture --test-threads 2 fuzz_
echo "== fuzz: done in $(( $(date +%s) - start )) s"
