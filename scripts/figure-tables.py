#!/usr/bin/env python3
"""Markdown tables from the JSON that `whole_body_servo experiment --json` writes, for
scripts/figures.sh (which says what runs produce the files).

usage:
  figure-tables.py calibration SEED_JSON...     the rows compared with the paper, one file a seed
  figure-tables.py robust SEED_JSON...          the -robust rows against their simulation rows
  figure-tables.py rates JSON                   successes and failures of each row of one run
  figure-tables.py solvers DENSE_JSON CLARABEL_JSON   the same run with each solver
  figure-tables.py variant LABEL SEED_JSON...   one row of scripts/calibration-variants.sh's table

Each file's seed is read from the file itself. Plain Python 3, no ROS modules."""
import json
import sys

PAPER_ROWS = ["real-arm-front", "real-base-front", "real-base-side"]
ROBUST_ROWS = [
    ("real-arm-front-robust", "arm-realistic"),
    ("real-base-front-robust", "base-front"),
    ("real-base-side-robust", "base-side"),
]


def load(path):
    with open(path, encoding="utf-8") as f:
        run = json.load(f)
    return run["seed"], {s["name"]: s for s in run["scenarios"]}


def runs(paths):
    """(seed, rows) of each file, by seed."""
    return sorted((load(p) for p in paths), key=lambda r: r[0])


def pct(row):
    return round(100 * row["successes"] / row["trials"])


def slash(values):
    return " / ".join(str(v) for v in values)


def seeds_label(seeds):
    return slash(seeds)


def failures(rows):
    """`cause` a / b / c, with the lost goals' reasons, over the rows of several seeds."""
    causes = sorted({c for r in rows for c in r["failures"]})
    if not causes:
        return "–"
    parts = []
    for cause in causes:
        text = f"`{cause}` {slash(r['failures'].get(cause, 0) for r in rows)}"
        if cause == "lost_goal":
            reasons = sorted({k for r in rows for k in r.get("lost_goal_reasons") or {}})
            inner = ", ".join(
                f"`{k}` {slash((r.get('lost_goal_reasons') or {}).get(k, 0) for r in rows)}"
                for k in reasons
            )
            if inner:
                text += f" ({inner})"
        parts.append(text)
    return "; ".join(parts)


def calibration(paths):
    all_runs = runs(paths)
    first, rest = all_runs[:3], all_runs[3:]
    head = f"ours, seed {seeds_label([s for s, _ in first])}"
    if rest:
        head += f" ({seeds_label([s for s, _ in rest])})"
    print(f"| row | paper | {head} | our failures, seed {seeds_label([s for s, _ in first])} |")
    print("|---|---|---|---|")
    for name in PAPER_ROWS:
        rows = [r[name] for _, r in all_runs]
        paper = round(100 * rows[0]["paper_success_rate"])
        rates = f"**{slash(pct(r) for r in rows[:3])} %**"
        if rest:
            rates += f" ({slash(pct(r) for r in rows[3:])} %)"
        print(f"| {name} | {paper} % | {rates} | {failures(rows[:3])} |")


def seconds(value):
    return "–" if value is None else f"{value:.1f}"


def robust(paths):
    all_runs = runs(paths)
    seeds = [s for s, _ in all_runs]
    cells = " | ".join(f"seed {s}" for s in seeds)
    print(
        f"| row | {cells} | median time to goal, seeds {seeds_label(seeds)} "
        f"| the simulation row's median | failures, seeds {seeds_label(seeds)} |"
    )
    print("|---|" + "---|" * (len(seeds) + 3))
    for name, simulated in ROBUST_ROWS:
        rows = [r[name] for _, r in all_runs]
        sims = [r[simulated] for _, r in all_runs]
        rates = " | ".join(f"**{pct(r)} %**" for r in rows)
        medians = slash(seconds(r["median_time_s"]) for r in rows) + " s"
        sim_medians = f"{simulated}: " + slash(seconds(r["median_time_s"]) for r in sims) + " s"
        print(f"| {name} | {rates} | {medians} | {sim_medians} | {failures(rows)} |")


def rates(path):
    seed, rows = load(path)
    print(f"| scenario (seed {seed}) | trials | successes | rate | paper | failures |")
    print("|---|---|---|---|---|---|")
    for name, r in rows.items():
        paper = "–" if r["paper_success_rate"] is None else f"{round(100 * r['paper_success_rate'])} %"
        print(f"| {name} | {r['trials']} | {r['successes']} | {pct(r)} % | {paper} | {failures([r])} |")


def solvers(dense_path, clarabel_path):
    seed, dense = load(dense_path)
    _, clarabel = load(clarabel_path)
    same = [n for n in dense if dense[n]["successes"] == clarabel[n]["successes"]]
    print(f"| scenario (seed {seed}) | trials | `solver: dense` | `solver: clarabel` |")
    print("|---|---|---|---|")
    for name in dense:
        d, c = dense[name], clarabel[name]
        if name in same:
            continue
        print(f"| {name} | {d['trials']} | {d['successes']} | {c['successes']} |")
    print(f"| the other {len(same)} rows | | the same successes | the same successes |")


def variant(label, paths):
    all_runs = runs(paths)
    cells = [f"{slash(pct(r[name]) for _, r in all_runs)} %" for name in PAPER_ROWS]
    print(f"| {label} | " + " | ".join(cells) + " |")


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    kind, args = sys.argv[1], sys.argv[2:]
    if kind == "calibration":
        calibration(args)
    elif kind == "robust":
        robust(args)
    elif kind == "rates" and len(args) == 1:
        rates(args[0])
    elif kind == "solvers" and len(args) == 2:
        solvers(*args)
    elif kind == "variant" and len(args) >= 2:
        variant(args[0], args[1:])
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main()
