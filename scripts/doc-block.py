#!/usr/bin/env python3
"""Replaces a generated block of a Markdown file with standard input.

usage: doc-block.py FILE NAME < CONTENT

A block is the text between the line `<!-- figures.sh: NAME -->` and the next line
`<!-- /figures.sh -->`; both marker lines stay. scripts/figures.sh writes every table
and figure list the docs show this way, and tests/docs_figures.rs reads the
experiment's blocks back. A missing or unterminated block is an error naming the file
and the block (nothing is written then)."""
import sys

END = "<!-- /figures.sh -->"


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__.strip().splitlines()[2])
    path, name = sys.argv[1], sys.argv[2]
    begin = f"<!-- figures.sh: {name} -->"
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    starts = [i for i, line in enumerate(lines) if line.strip() == begin]
    if len(starts) != 1:
        sys.exit(f"{path}: {len(starts)} lines '{begin}' (need exactly one)")
    start = starts[0]
    ends = [i for i in range(start + 1, len(lines)) if lines[i].strip() == END]
    if not ends:
        sys.exit(f"{path}: block '{name}' has no '{END}' line after it")
    content = sys.stdin.read().rstrip("\n").split("\n")
    lines[start + 1 : ends[0]] = content
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(lines))


if __name__ == "__main__":
    main()
