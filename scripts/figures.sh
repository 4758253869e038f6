#!/usr/bin/env bash
# Regenerates every table and figure the documentation shows, from the commands that
# measure them, and writes them into the docs' generated blocks (between
# `<!-- figures.sh: NAME -->` and `<!-- /figures.sh -->`, see scripts/doc-block.py).
# Raw outputs are kept in out/figures/.
#
# usage: scripts/figures.sh [PART...]    (no PART: every part, in this order)
#        scripts/figures.sh --list
#
# Parts (times in release on the 2-core development machine):
#   experiment   the main command (seed 1): README's table, the following and jog tables
#                of docs/experiments.md, docs/figures/*.png|svg  (about 1 min)
#   calibration  the three rows compared with the paper, seeds 1-6  (about 2 min)
#   robust       the -robust rows and their simulation rows, seeds 1-3  (about 2 min)
#   paper-cost   the paper's cost alone (config/mbot_paper_cost.yaml), seed 1  (< 1 min)
#   variants     SLOW: scripts/calibration-variants.sh, 10 variants x 3 seeds  (5-10 min)
#   solvers      SLOW: the main command with `solver: clarabel` against the default  (2-3 min)
#   agreement    SLOW: tests/control_dense_solver.rs in release, its figures  (3-5 min)
#   benches      SLOW: every bench and examples/tick_latency.rs  (30-45 min)
#
# The experiment part is deterministic (seeded; tests/docs_figures.rs checks the README's
# table and docs/figures against the main command). The benches' figures are timings
# of this machine: compare within one run, not across machines or days.
set -euo pipefail
cd "$(dirname "$0")/.."

all_parts=(experiment calibration robust paper-cost variants solvers agreement benches)
if [ "${1:-}" = "--list" ]; then
  # The parts as this header describes them.
  sed -n '/^# Parts/,/^#$/p' scripts/figures.sh | sed -e '1d' -e '$d' -e 's/^# //'
  exit 0
fi
parts=("$@")
[ ${#parts[@]} -gt 0 ] || parts=("${all_parts[@]}")
for part in "${parts[@]}"; do
  case " ${all_parts[*]} " in
    *" $part "*) ;;
    *) echo "unknown part '$part' (parts: ${all_parts[*]})" >&2; exit 2 ;;
  esac
done

raw=out/figures
mkdir -p "$raw"
block() { python3 scripts/doc-block.py "$@"; }
fenced() { echo '```text'; cat; echo '```'; }
say() { echo "== figures.sh $*" >&2; }

cargo build --release --quiet
binary="${CARGO_TARGET_DIR:-$PWD/target}/release/whole_body_servo"
experiment() { "$binary" experiment "$@"; }

# The main command's output, with the wall time and thread count (which vary from run
# to run and machine to machine) elided as `…`: the README quotes the rest line for line.
elide_wall_time() {
  sed -E 's/^([0-9]+ trials in )[0-9.]+( s wall time \(seed [0-9]+, )[0-9]+( threads\))$/\1…\2…\3/'
}

# The section of the main command's output that starts with a line beginning WORD, up
# to the next blank line or the wall-time line.
section() {
  awk -v word="$1" '$1 == word { on = 1 } on && (NF == 0 || / trials in /) { exit } on { print }'
}

part_experiment() {
  say "experiment: cargo run --release -- experiment --out out/experiment --json out/experiment.json"
  cargo run --release --quiet -- experiment --out out/experiment --json out/experiment.json \
    >"$raw/experiment.txt"
  elide_wall_time <"$raw/experiment.txt" | fenced | block README.md experiment
  section following <"$raw/experiment.txt" | fenced | block docs/experiments.md experiment-following
  section jog <"$raw/experiment.txt" | fenced | block docs/experiments.md experiment-jog
  grep ' trials in ' "$raw/experiment.txt" |
    sed 's/^/`cargo run --release -- experiment --out out\/experiment --json out\/experiment.json`: /' |
    block docs/performance.md experiment-wall-time
  mkdir -p docs/figures
  cp out/experiment/*.png out/experiment/*.svg docs/figures/
}

part_calibration() {
  local files=()
  for seed in 1 2 3 4 5 6; do
    say "calibration: seed $seed"
    experiment --scenario real-arm-front --scenario real-base-front --scenario real-base-side \
      --seed "$seed" --json "$raw/calibration-$seed.json" >/dev/null
    files+=("$raw/calibration-$seed.json")
  done
  python3 scripts/figure-tables.py calibration "${files[@]}" | block docs/experiments.md calibration
}

part_robust() {
  local files=()
  for seed in 1 2 3; do
    say "robust: seed $seed"
    experiment --scenario real-arm-front-robust --scenario real-base-front-robust \
      --scenario real-base-side-robust --scenario arm-realistic --scenario base-front \
      --scenario base-side --seed "$seed" --json "$raw/robust-$seed.json" >/dev/null
    files+=("$raw/robust-$seed.json")
  done
  python3 scripts/figure-tables.py robust "${files[@]}" | block docs/experiments.md robust
}

part_paper-cost() {
  say "paper-cost"
  experiment --config config/mbot_paper_cost.yaml --scenario arm-random --scenario arm-realistic \
    --scenario base-front --scenario base-side --json "$raw/paper-cost.json" >/dev/null
  python3 scripts/figure-tables.py rates "$raw/paper-cost.json" | block docs/experiments.md paper-cost
}

part_variants() {
  say "variants: scripts/calibration-variants.sh"
  bash scripts/calibration-variants.sh | tee "$raw/variants.md" | block docs/experiments.md variants
}

part_solvers() {
  say "solvers: the main command with solver: clarabel, the fixture bags replayed with it"
  local config="$raw/mbot-clarabel.yaml"
  sed -E 's/^solver: dense\b/solver: clarabel/' config/mbot.yaml >"$config"
  grep -q '^solver: clarabel' "$config" || { echo "config/mbot.yaml has no 'solver: dense' line" >&2; exit 1; }
  experiment --json "$raw/solver-dense.json" >"$raw/solver-dense.txt"
  experiment --config "$config" --json "$raw/solver-clarabel.json" >"$raw/solver-clarabel.txt"
  {
    python3 scripts/figure-tables.py solvers "$raw/solver-dense.json" "$raw/solver-clarabel.json"
    echo
    echo "The same run's wall time (seed 1): \`solver: dense\` $(grep -o '[0-9.]* s wall' "$raw/solver-dense.txt"), \`solver: clarabel\` $(grep -o '[0-9.]* s wall' "$raw/solver-clarabel.txt")."
    echo
    echo "| fixture bag, exact replay with \`--set solver=clarabel\` | against the recorded (dense) commands |"
    echo "|---|---|"
    local bag
    for bag in front side moving filtered; do
      "$binary" replay "tests/fixtures/bags/$bag.bag" --set solver=clarabel >"$raw/replay-clarabel-$bag.txt"
      echo "| \`$bag.bag\` | $(sed -n 's/^vs the recorded diagnostics: //p' "$raw/replay-clarabel-$bag.txt") |"
    done
  } | block docs/controller.md solvers
}

part_agreement() {
  say "agreement: cargo test --release --test control_dense_solver -- --nocapture"
  cargo test --release --quiet --test control_dense_solver -- --nocapture >"$raw/agreement.txt" 2>&1
  grep ' programs: ' "$raw/agreement.txt" | fold -s -w 100 | sed 's/ *$//' | fenced |
    block docs/controller.md agreement
}

part_benches() {
  local b
  for b in control worst_tick replay ros_latency ros_inputs dynamixel; do
    say "benches: cargo bench --bench $b"
    cargo bench --quiet --bench "$b" >"$raw/bench-$b.txt" 2>&1
  done
  say "benches: cargo bench --features kdl --bench kinematics"
  cargo bench --quiet --features kdl --bench kinematics >"$raw/bench-kinematics.txt" 2>&1
  for flags in "" "--clarabel" "--collision" "--collision --clarabel"; do
    say "benches: cargo run --release --example tick_latency -- $flags"
    # shellcheck disable=SC2086 # the flags are words
    cargo run --release --quiet --example tick_latency -- $flags
  done >"$raw/tick-latency.txt" 2>&1
  python3 scripts/bench-tables.py "$raw"
}

for part in "${parts[@]}"; do
  "part_$part"
done
say "done: ${parts[*]}"
