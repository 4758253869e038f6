#!/usr/bin/env bash
# What was tried to bring the side row (real-base-side) to the paper's 75 %: each
# variant is one change against the committed real-robot-like model, run on the three
# rows compared with the paper (real-arm-front, real-base-front, real-base-side; 100
# trials each) on seeds 1-3. Prints the Markdown table docs/experiments.md shows
# (scripts/figures.sh variants writes it there); progress goes to stderr.
#
# A camera variant runs `experiment --robot` on a copy of robots/ whose
# head_camera_joint was moved; a model variant runs `--real-like-config` on a copy of
# config/real_like.yaml with one value changed. Slow: 10 variants x 3 seeds x 300
# trials, about 5-10 minutes in release on 2 cores.
#
# usage: scripts/calibration-variants.sh [SEED...]   (default: 1 2 3)
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || seeds=(1 2 3)

cargo build --release --quiet
binary="${CARGO_TARGET_DIR:-$repo/target}/release/whole_body_servo"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The committed camera: 0.10 m ahead of the pan axis and 0.15 m above the pan joint
# (0.765 m), 35 degrees down: 0.915 m above the floor.
camera_origin='<origin xyz="0.1 0 0.15" rpy="0 0.6109 0"/>'
grep -qF "$camera_origin" robots/mbot.urdf ||
  { echo "robots/mbot.urdf: head_camera_joint origin is no longer '$camera_origin'" >&2; exit 1; }

# robot_with_camera NAME "X Y Z": a copy of robots/ with the camera at that origin.
robot_with_camera() {
  mkdir -p "$work/$1"
  cp robots/mbot.yaml "$work/$1/"
  sed "s|$camera_origin|<origin xyz=\"$2\" rpy=\"0 0.6109 0\"/>|" robots/mbot.urdf >"$work/$1/mbot.urdf"
  echo "$work/$1/mbot.yaml"
}

# model_with NAME 'sed expression': a copy of config/real_like.yaml with one line changed.
model_with() {
  sed -E "$2" config/real_like.yaml >"$work/$1.yaml"
  cmp -s config/real_like.yaml "$work/$1.yaml" && { echo "$1: '$2' changed nothing" >&2; exit 1; }
  echo "$work/$1.yaml"
}

# run LABEL [experiment options]: one table row over the seeds.
runs=0
run() {
  local label=$1
  shift
  local files=()
  for seed in "${seeds[@]}"; do
    runs=$((runs + 1))
    local json="$work/run-$runs.json"
    echo "calibration-variants: $label, seed $seed" >&2
    "$binary" experiment --scenario real-arm-front --scenario real-base-front \
      --scenario real-base-side --seed "$seed" --json "$json" "$@" >/dev/null
    files+=("$json")
  done
  python3 scripts/figure-tables.py variant "$label" "${files[@]}"
}

envelope='s/^(  envelope_margin:) 0\.015/\1'
echo "| variant (evidence) | real-arm-front, seed $(IFS=/; echo "${seeds[*]}" | sed 's|/| / |g') | real-base-front | real-base-side |"
echo "|---|---|---|---|"
run "committed: camera 0.10 m ahead of the pan axis, 0.915 m high"
run "camera *on top* of the head (paper §VIII: \"the camera located on top of Mbot head\"): on the pan axis, above the head's collision sphere, 1.01 m high" \
  --robot "$(robot_with_camera top '0 0 0.245')"
for height in 1.115 1.215 1.315; do
  z=$(python3 -c "print(round($height - 0.765, 3))")
  run "camera $height m high (0.10 m ahead of the pan axis, as committed)" \
    --robot "$(robot_with_camera "h$height" "0.1 0 $z")"
done
run "\`envelope_margin\` 0.02 m (the top of the 1-2 cm the public collision boxes exceed the parts by)" \
  --real-like-config "$(model_with margin20 "$envelope 0.02/")"
run "\`envelope_margin\` 0.025 m (beyond that evidence)" \
  --real-like-config "$(model_with margin25 "$envelope 0.025/")"
run "camera on top and \`envelope_margin\` 0.02 m" \
  --robot "$(robot_with_camera top2 '0 0 0.245')" \
  --real-like-config "$(model_with margin20b "$envelope 0.02/")"
run "pan limits ±85° (MBot's public joypad teleop, \`mbot_teleop\`, clamps its head yaw command to 5-175°)" \
  --real-like-config "$(model_with pan85 's/^(  pan_limits:) \[-1\.5708, 1\.5708\]/\1 [-1.4835, 1.4835]/')"
run "strict judge: \`observer\` resolutions 0 (the true error against the tolerances to the millimetre)" \
  --real-like-config "$(model_with strict 's/^(  (position|orientation)_resolution:) [0-9.]+/\1 0.0/')"
