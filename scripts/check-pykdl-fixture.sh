#!/usr/bin/env bash
# Regenerates the PyKDL fixture (tests/fixtures/pykdl_mbot.json) into a temp file
# and fails when it differs numerically (> 1e-12) from the committed one.
# Needs Debian's python3 with python3-pykdl and python3-yaml (not pyenv's python3).
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
python=/usr/bin/python3
committed="$repo/tests/fixtures/pykdl_mbot.json"

if ! "$python" -c 'import PyKDL, yaml' 2>/dev/null; then
    echo "check-pykdl-fixture: $python cannot import PyKDL and yaml;" \
         "install them with: apt-get install -y --no-install-recommends python3-pykdl python3-yaml" >&2
    exit 1
fi
if [[ ! -f "$committed" ]]; then
    echo "check-pykdl-fixture: $committed is missing" >&2
    exit 1
fi

fresh="$(mktemp --suffix=.json)"
trap 'rm -f "$fresh"' EXIT
"$python" "$repo/tests/pykdl/gen_mbot_fixture.py" --output "$fresh"
"$python" "$repo/tests/pykdl/compare_fixtures.py" "$committed" "$fresh" 1e-12
