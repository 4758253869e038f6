#!/usr/bin/python3
"""Compares two PyKDL fixture files numerically.

    compare_fixtures.py COMMITTED REGENERATED [TOLERANCE]

Exit status 0 when both have the same chain, joints and sample labels and every
number (q, position, rotation, jacobian) agrees within TOLERANCE (default
1e-12); 1 otherwise, naming the first sample and field that differ.
"""

import json
import sys

FIELDS = ("q", "position", "rotation", "jacobian")


def flatten(value):
    if isinstance(value, list):
        for item in value:
            yield from flatten(item)
    else:
        yield float(value)


def main():
    if len(sys.argv) not in (3, 4):
        print(__doc__, file=sys.stderr)
        return 2
    committed_path, fresh_path = sys.argv[1], sys.argv[2]
    tolerance = float(sys.argv[3]) if len(sys.argv) == 4 else 1e-12
    with open(committed_path) as f:
        committed = json.load(f)
    with open(fresh_path) as f:
        fresh = json.load(f)
    for key in ("urdf", "root", "tip", "joints"):
        if committed.get(key) != fresh.get(key):
            print(f"FIXTURE MISMATCH: '{key}' is {committed.get(key)!r} in {committed_path} "
                  f"but {fresh.get(key)!r} when regenerated", file=sys.stderr)
            return 1
    labels_a = [s["label"] for s in committed["samples"]]
    labels_b = [s["label"] for s in fresh["samples"]]
    if labels_a != labels_b:
        print(f"FIXTURE MISMATCH: sample labels differ ({len(labels_a)} committed, "
              f"{len(labels_b)} regenerated)", file=sys.stderr)
        return 1
    worst = 0.0
    failures = []
    for a, b in zip(committed["samples"], fresh["samples"]):
        for field in FIELDS:
            va, vb = list(flatten(a[field])), list(flatten(b[field]))
            if len(va) != len(vb):
                failures.append(f"{a['label']}.{field}: {len(va)} vs {len(vb)} values")
                continue
            diff = max((abs(x - y) for x, y in zip(va, vb)), default=0.0)
            worst = max(worst, diff)
            if not diff <= tolerance:
                failures.append(f"{a['label']}.{field}: max difference {diff:.3e}")
    if failures:
        print(f"FIXTURE MISMATCH: {committed_path} differs from a fresh PyKDL run by more than "
              f"{tolerance:g}:", file=sys.stderr)
        for line in failures[:20]:
            print("  " + line, file=sys.stderr)
        print("Regenerate it with: /usr/bin/python3 tests/pykdl/gen_mbot_fixture.py "
              f"--output {committed_path}", file=sys.stderr)
        return 1
    print(f"fixture OK: {len(labels_a)} samples, max difference {worst:.3e} (tolerance {tolerance:g})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
