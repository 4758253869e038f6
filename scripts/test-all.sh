#!/usr/bin/env bash
# Runs every test of the project, as CI does: installs the Debian packages first,
# then format/lint checks, the whole test suite with all features (KDL parity,
# ROS end-to-end tests on private roscores), and the PyKDL fixture check.
# Nothing is skipped: a missing dependency is an error.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
# Public robot descriptions with their meshes (PyPI example-robot-data, pinned), for
# the TIAGo and mobile UR5 examples and tests: package:// URIs resolve through it.
ROBOT_DATA=$(bash scripts/robot-data.sh)
export ROS_PACKAGE_PATH="$ROBOT_DATA${ROS_PACKAGE_PATH:+:$ROS_PACKAGE_PATH}"

export CARGO_TERM_COLOR=never
echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy (all targets, all features)"
cargo clippy --workspace --all-targets --all-features -- -D warnings
echo "== cargo test (all features)"
cargo test --workspace --all-features --no-fail-fast
for check in scripts/check-*.sh; do
  [ -e "$check" ] || continue
  echo "== $check"
  bash "$check"
done
echo "== all tests passed"
