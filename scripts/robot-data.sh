#!/usr/bin/env bash
# Installs the public robot descriptions the examples and tests use, from PyPI's
# `example-robot-data` wheel (pinned version and SHA-256), into an ignored folder:
#
#   .cache/robot-data/share/example-robot-data/{package.xml, robots/tiago_description,
#       robots/ur_description, robots/z1_description, robots/pr2_description,
#       robots/panda_description}
#
# so that `package://example-robot-data/...` resolves with
#   ROS_PACKAGE_PATH=$PWD/.cache/robot-data/share
# (the URDFs' mesh URIs, `robots/*/` configs of this project, the tests). Nothing from
# the wheel is committed. Idempotent: a second run only checks the files are there.
# Prints the folder to put on ROS_PACKAGE_PATH.
#
# Override the folder with WBS_ROBOT_DATA=/some/dir (it gets `share/` inside).
set -euo pipefail
cd "$(dirname "$0")/.."

VERSION=6.0.0
WHEEL=example_robot_data-${VERSION}-0-py3-none-any.whl
SHA256=424092a8093411ac2cd4ccc0572382bfc6b5eb4833aa984ef5e671dd67cd0a6e
ROOT=${WBS_ROBOT_DATA:-$PWD/.cache/robot-data}
SHARE=$ROOT/share
PREFIX=cmeel.prefix/share/example-robot-data
PARTS=(package.xml robots/tiago_description robots/ur_description robots/z1_description
       robots/pr2_description robots/panda_description)
# The stamp names the version and the parts: a new part installs again.
STAMP=$SHARE/example-robot-data/.installed-$VERSION-$(echo "${PARTS[*]}" | sha256sum | cut -c1-12)

if [ -f "$STAMP" ]; then
  echo "$SHARE"
  exit 0
fi

mkdir -p "$ROOT"
if [ ! -f "$ROOT/$WHEEL" ] || ! echo "$SHA256  $ROOT/$WHEEL" | sha256sum -c --status; then
  rm -f "$ROOT/$WHEEL"
  PY=python3
  $PY -m pip --version >/dev/null 2>&1 || PY=/usr/bin/python3
  $PY -m pip --version >/dev/null 2>&1 || {
    echo "robot-data: no pip (install python3-pip) to download example-robot-data $VERSION" >&2
    exit 1
  }
  echo "robot-data: downloading example-robot-data $VERSION from PyPI (about 130 MB)" >&2
  $PY -m pip download --quiet --no-deps --only-binary=:all: \
    "example-robot-data==$VERSION" -d "$ROOT" >&2
fi
echo "$SHA256  $ROOT/$WHEEL" | sha256sum -c --status || {
  echo "robot-data: $ROOT/$WHEEL does not have the pinned SHA-256 $SHA256" >&2
  exit 1
}

rm -rf "$SHARE.tmp"
mkdir -p "$SHARE.tmp"
patterns=()
for part in "${PARTS[@]}"; do
  if [ "$part" = package.xml ]; then
    patterns+=("$PREFIX/$part")
  else
    patterns+=("$PREFIX/$part/*")
  fi
done
# The wheel is a zip; Python's zipfile (no unzip needed) extracts the parts.
PY=python3
command -v "$PY" >/dev/null || PY=/usr/bin/python3
"$PY" - "$ROOT/$WHEEL" "$SHARE.tmp" "${patterns[@]}" <<'EOF'
import fnmatch, sys, zipfile
wheel, out, patterns = sys.argv[1], sys.argv[2], sys.argv[3:]
prefix = "cmeel.prefix/share/"
with zipfile.ZipFile(wheel) as z:
    names = [n for n in z.namelist() if any(fnmatch.fnmatch(n, p) for p in patterns)]
    if not names:
        sys.exit("robot-data: nothing matched in the wheel")
    for n in names:
        data = z.read(n)
        path = out + "/" + n[len(prefix):]
        import os
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "wb") as f:
            f.write(data)
EOF
rm -rf "$SHARE"
mv "$SHARE.tmp" "$SHARE"
touch "$STAMP"
echo "robot-data: installed $(find "$SHARE" -type f | wc -l) files under $SHARE" >&2
echo "$SHARE"
