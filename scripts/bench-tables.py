#!/usr/bin/env python3
"""Writes the bench tables of docs/performance.md and the README's performance table
from the raw outputs `scripts/figures.sh benches` keeps in DIR (out/figures):
bench-<name>.txt (criterion benches and the plain-program benches, stdout and stderr)
and tick-latency.txt (examples/tick_latency.rs, four runs).

usage: bench-tables.py DIR

Criterion figures are its point estimates (the middle of the `time: [low est high]`
line). A bench id or line missing from its output is an error naming the file."""
import os
import re
import subprocess
import sys

UNITS = {"ps": 1e-6, "ns": 1e-3, "µs": 1.0, "us": 1.0, "ms": 1e3, "s": 1e6}
TIME = re.compile(r"time:\s+\[\S+ \S+ (\S+) (\S+) \S+ \S+\]")


def read(directory, name):
    path = os.path.join(directory, name)
    try:
        with open(path, encoding="utf-8") as f:
            return path, f.read()
    except OSError as e:
        sys.exit(f"{path}: {e} (run scripts/figures.sh benches)")


def criterion(directory, bench):
    """{id: microseconds} from a criterion bench's output."""
    path, text = read(directory, f"bench-{bench}.txt")
    times, name = {}, None
    for line in text.splitlines():
        match = TIME.search(line)
        head = line[: match.start()].strip() if match else line.strip()
        if match:
            name = head or name
            times[name] = float(match.group(1)) * UNITS[match.group(2)]
            name = None
        elif line and not line[0].isspace() and not line.startswith(("Benchmarking", "Found")):
            name = head
    if not times:
        sys.exit(f"{path}: no criterion figures")
    return path, times


def get(path, times, key):
    if key not in times:
        sys.exit(f"{path}: no figure for '{key}' (have {', '.join(sorted(times))})")
    return times[key]


def us(value):
    if value >= 1000:
        return f"{value / 1000:.2f} ms"
    if value >= 10:
        return f"{value:.1f} µs"
    if value >= 1:
        return f"{value:.2f} µs"
    return f"{value * 1000:.0f} ns"


def fenced(lines):
    return "```text\n" + "\n".join(lines) + "\n```"


def write(name, content, file="docs/performance.md"):
    subprocess.run(
        [sys.executable, "scripts/doc-block.py", file, name], input=content + "\n", text=True, check=True
    )


def lines_matching(directory, name, pattern):
    path, text = read(directory, name)
    found = [line.rstrip() for line in text.splitlines() if re.search(pattern, line)]
    if not found:
        sys.exit(f"{path}: no line matching '{pattern}'")
    return found


def kinematics(directory):
    path, t = criterion(directory, "kinematics")
    rows = ["| MBot's 7-DoF chain `base_link → left_arm_virtual_endeffector` | Rust | orocos KDL | Rust / KDL |", "|---|---|---|---|"]
    for bench, what in [
        ("fk", "forward kinematics (`fk/*`)"),
        ("jacobian", "geometric Jacobian (`jacobian/*`)"),
        ("extended_jacobian", "10-column extended Jacobian (`extended_jacobian/*`)"),
    ]:
        rust, kdl = get(path, t, f"{bench}/rust"), get(path, t, f"{bench}/kdl")
        rows.append(f"| {what} | {us(rust)} | {us(kdl)} | {rust / kdl:.2f}× |")
    write("bench-kinematics", "\n".join(rows))


CONTROL_PAIRS = [
    ("arm", "frozen state, arm only", "tick_dense/arm", "tick/arm"),
    ("arm_base", "frozen state, arm + omni base", "tick_dense/arm_base", "tick/arm_base"),
    (
        "arm_base_collision",
        "frozen state, arm + base, self-collision and a table in reach",
        "tick_dense/arm_base_collision",
        "tick/arm_base_collision",
    ),
    ("loop", "closed loop, arm + base, a new goal every 10 s", "tick_loop_dense/arm_base", "tick_loop/arm_base"),
    (
        "loop_collision",
        "closed loop with self-collision and the table",
        "tick_loop_dense/arm_base_collision",
        "tick_loop/arm_base_collision",
    ),
]


def control(directory):
    path, t = criterion(directory, "control")
    rows = ["| one controller tick | `solver: dense` | `solver: clarabel` | dense / Clarabel |", "|---|---|---|---|"]
    for _, what, dense, clarabel in CONTROL_PAIRS:
        d, c = get(path, t, dense), get(path, t, clarabel)
        rows.append(f"| {what} (`{dense}`, `{clarabel}`) | **{us(d)}** | {us(c)} | {d / c:.2f}× |")
    base = get(path, t, "tick/arm_base")
    rows += [
        "",
        "| Clarabel's set-up, arm + base | tick | against `tick/arm_base` |",
        "|---|---|---|",
        f"| data updated in place (`tick/arm_base`, the default) | {us(base)} | 1.00× |",
    ]
    for key, what in [
        ("tick_rebuild/arm_base", "a fresh solver every tick (`solver_reuse: false`)"),
        ("tick_fixed_structure/arm_base", "every barrier cone always present (`solver_fixed_structure: true`)"),
    ]:
        v = get(path, t, key)
        rows.append(f"| {what} (`{key}`) | {us(v)} | {v / base:.2f}× |")
    write("bench-control", "\n".join(rows))
    return t


def simple(directory, bench, block, what):
    path, t = criterion(directory, bench)
    rows = [f"| {what} | time |", "|---|---|"]
    rows += [f"| `{k}` | {us(v)} |" for k, v in t.items()]
    write(block, "\n".join(rows))


def replay(directory):
    path, t = criterion(directory, "replay")
    _, text = read(directory, "bench-replay.txt")
    seconds = {m.group(1): float(m.group(2)) for m in re.finditer(r"^(replay_\w+): .*?([0-9.]+) s of bag", text, re.M)}
    rows = ["| replay (reading and decoding the bag included) | time | bag | × real time |", "|---|---|---|---|"]
    for key, what in [
        ("replay_front_exact", "`front.bag` (uncompressed), exact"),
        ("replay_front_aligned", "`front.bag`, time-aligned"),
        ("replay_side_exact", "`side.bag` (bz2, the base moving), exact"),
        ("replay_side_aligned", "`side.bag`, time-aligned"),
        ("replay_60s_aligned", "60 s of `moving.bag` tiled (lz4), time-aligned, every tick solving"),
    ]:
        v = get(path, t, key)
        if key not in seconds:
            sys.exit(f"{path}: no bag length printed for {key}")
        rows.append(f"| {what} (`{key}`) | {us(v)} | {seconds[key]:.2f} s | {seconds[key] * 1e6 / v:.0f}× |")
    write("bench-replay", "\n".join(rows))
    return t, seconds


def worst_tick(directory):
    _, text = read(directory, "bench-worst_tick.txt")
    lines = [l.rstrip() for l in text.splitlines()]
    start = next((i for i, l in enumerate(lines) if l.startswith("worst tick:")), None)
    if start is None:
        sys.exit("bench-worst_tick.txt: no 'worst tick:' line")
    body = [l for l in lines[start:] if l and not l.startswith(("Finished", "Running", "warning", "note"))]
    write("bench-worst-tick", fenced(body))
    figures = {}
    for l in body:
        parts = l.split()
        if parts and parts[0] in ("clarabel", "dense") and len(parts) >= 9:
            figures[parts[0]] = {"p50": float(parts[2]), "p99": float(parts[3]), "max": float(parts[5])}
    if set(figures) != {"clarabel", "dense"}:
        sys.exit("bench-worst_tick.txt: no figures for both solvers")
    return figures


def tick_latency(directory):
    body = lines_matching(directory, "tick-latency.txt", r"^(collision |searching ticks)")
    write("bench-tick-latency", fenced(body))


def ros_latency(directory):
    body = lines_matching(directory, "bench-ros_latency.txt", r"(joint_states -> all 8|controller tick|transport floor:)")
    write("bench-ros-latency", fenced(body))
    text = "\n".join(body)
    node = re.search(r"^whole_body_servo node[^:]*: joint_states -> all 8 .*?p50 ([0-9.]+) ms.*?p99 ([0-9.]+) ms", text, re.M)
    floor = re.search(r"floor[^:]*: joint_states -> all 8 .*?p50 ([0-9.]+) ms.*?p99 ([0-9.]+) ms", text, re.M)
    tick = re.search(r"controller tick.*?p50 ([0-9.]+) ms, p99 ([0-9.]+) ms", text)
    if not (node and floor and tick):
        sys.exit("bench-ros_latency.txt: the node's, the floor's or the tick's figures are missing")
    return node.groups(), floor.groups(), tick.groups()


def readme(control_t, worst, replay_t, seconds, ros):
    node, floor, tick = ros
    rows = [
        "| measure | `solver: dense` (default) | `solver: clarabel` | command |",
        "|---|---|---|---|",
        f"| one tick, MBot arm + base, frozen state | **{us(control_t['tick_dense/arm_base'])}** | {us(control_t['tick/arm_base'])} | `cargo bench --bench control` |",
        f"| the same with self-collision and a table in reach | **{us(control_t['tick_dense/arm_base_collision'])}** | {us(control_t['tick/arm_base_collision'])} | same |",
        f"| worst tick over 10⁵ closed-loop experiment ticks: p50 / max | **{worst['dense']['p50']:.0f} / {worst['dense']['max']:.0f} µs** | {worst['clarabel']['p50']:.0f} / {worst['clarabel']['max']:.0f} µs | `cargo bench --bench worst_tick` |",
        f"| the node: `/joint_states` in → all 8 commands out, p50 / p99 (a node that only republishes zeros: {floor[0]} / {floor[1]} ms) | **{node[0]} / {node[1]} ms**, its tick {tick[0]} / {tick[1]} ms | – | `cargo bench --bench ros_latency` |",
        f"| replaying a 60 s bag, time-aligned, every tick solving | **{us(replay_t['replay_60s_aligned'])}** ({seconds['replay_60s_aligned'] * 1e6 / replay_t['replay_60s_aligned']:.0f}× real time) | – | `cargo bench --bench replay` |",
    ]
    write("readme-performance", "\n".join(rows), file="README.md")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    directory = sys.argv[1]
    kinematics(directory)
    control_t = control(directory)
    worst = worst_tick(directory)
    tick_latency(directory)
    ros = ros_latency(directory)
    replay_t, seconds = replay(directory)
    simple(directory, "ros_inputs", "bench-ros-inputs", "the node's inputs")
    simple(directory, "dynamixel", "bench-dynamixel", "Dynamixel")
    readme(control_t, worst, replay_t, seconds, ros)


if __name__ == "__main__":
    main()
